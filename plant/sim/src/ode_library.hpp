#pragma once
// The one process-wide owner of ODE's global initialisation (dInitODE2 / dCloseODE).

namespace rwbc::plant_sim::detail {

// Holding an instance keeps ODE initialised; the last one to go closes it. Also allocates
// ODE's per-thread collision data for the constructing thread.
class OdeLibrary {
 public:
  OdeLibrary();
  ~OdeLibrary();
  OdeLibrary(const OdeLibrary&) = delete;
  OdeLibrary& operator=(const OdeLibrary&) = delete;
  OdeLibrary(OdeLibrary&&) = delete;
  OdeLibrary& operator=(OdeLibrary&&) = delete;
};

}  // namespace rwbc::plant_sim::detail
