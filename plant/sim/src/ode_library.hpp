#pragma once
// The one process-wide owner of ODE's global initialisation (dInitODE2 / dCloseODE), and the
// handler that says which plant step an ODE message is about.

#include <cstdint>
#include <vector>

#include "rwbc/plant_sim/plant.hpp"

namespace rwbc::plant_sim::detail {

// Holding an instance keeps ODE initialised; the last one to go closes it. Also allocates
// ODE's per-thread collision data for the constructing thread, and routes ODE's messages
// ("LCP internal error", ...) through a handler that appends the step context below.
class OdeLibrary {
 public:
  OdeLibrary();
  ~OdeLibrary();
  OdeLibrary(const OdeLibrary&) = delete;
  OdeLibrary& operator=(const OdeLibrary&) = delete;
  OdeLibrary(OdeLibrary&&) = delete;
  OdeLibrary& operator=(OdeLibrary&&) = delete;
};

// The step ODE solves on this thread: what its messages are about.
struct OdeStepContext {
  std::uint64_t step{0};  // the step being taken (sensors' step + 1)
  double time_s{0.0};     // simulated time at its start
  int bodies{0};
  const std::vector<ContactInfo>* contacts{nullptr};  // the contacts of that step
};

// Makes \p context (or none) the one ODE's messages on this thread are reported with; it must
// live until replaced. ForgetStepContext(c) clears it if it is \p c.
void SetStepContext(const OdeStepContext* context) noexcept;
void ForgetStepContext(const OdeStepContext* context) noexcept;

}  // namespace rwbc::plant_sim::detail
