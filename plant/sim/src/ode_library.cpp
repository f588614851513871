#include "ode_library.hpp"

#include <ode/ode.h>

#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <string>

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

thread_local const OdeStepContext* step_context = nullptr;

// ODE's messages are warnings its solver goes on after (an LCP it could not solve exactly is
// solved approximately); said with the step, the bodies and the contacts of that step, they
// can be traced to what the plant was doing.
void PrintOdeMessage(int num, const char* format, va_list args) {
  char text[512];
  std::vsnprintf(text, sizeof text, format, args);
  std::string where;
  if (const OdeStepContext* c = step_context) {
    char head[128];
    std::snprintf(head, sizeof head, " (plant step %llu, t = %.3f s, %d bodies, ",
                  static_cast<unsigned long long>(c->step), c->time_s, c->bodies);
    where = head;
    const std::size_t n = c->contacts != nullptr ? c->contacts->size() : 0;
    where += std::to_string(n) + (n == 1 ? " contact" : " contacts");
    for (std::size_t i = 0; i < n && i < 8; ++i) {
      const ContactInfo& k = (*c->contacts)[i];
      where += (i == 0 ? ": " : ", ") + k.a + " - " + k.b;
    }
    where += n > 8 ? ", ...)" : ")";
  }
  std::fprintf(stderr, "ODE message %d: %s%s\n", num, text, where.c_str());
}

}  // namespace

OdeLibrary::OdeLibrary() {
  Registry& registry = GetRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  if (registry.users++ == 0) {
    dInitODE2(0);
    dSetMessageHandler(&PrintOdeMessage);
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

void SetStepContext(const OdeStepContext* context) noexcept { step_context = context; }

void ForgetStepContext(const OdeStepContext* context) noexcept {
  if (step_context == context) step_context = nullptr;
}

}  // namespace rwbc::plant_sim::detail
