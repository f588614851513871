#include "ode_library.hpp"

#include <ode/ode.h>

#include <mutex>

namespace rwbc::plant_sim::detail {
namespace {

struct Registry {
  std::mutex mutex;
  int users{0};
};

Registry& GetRegistry() {
  static Registry registry;
  return registry;
}

}  // namespace

OdeLibrary::OdeLibrary() {
  Registry& registry = GetRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  if (registry.users++ == 0) {
    dInitODE2(0);
  }
  dAllocateODEDataForThread(dAllocateMaskAll);
}

OdeLibrary::~OdeLibrary() {
  Registry& registry = GetRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  if (--registry.users == 0) {
    dCloseODE();
  }
}

}  // namespace rwbc::plant_sim::detail
