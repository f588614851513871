#include "rwbc/core/tasks/gravity_task.hpp"

namespace rwbc::core {

void GravityTask::Compute(const TaskContext& ctx) noexcept {
  tau_ = mask_.cwiseProduct(ctx.ws.g);
  report_.torque_norm = tau_.norm();
  report_.active = true;
}

}  // namespace rwbc::core
