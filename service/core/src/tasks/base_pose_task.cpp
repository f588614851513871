#include "rwbc/core/tasks/base_pose_task.hpp"

#include <cmath>
#include <numbers>

namespace rwbc::core {

namespace {

double WrapAngle(double a) noexcept {
  return std::remainder(a, 2.0 * std::numbers::pi);  // (−π, π]
}

}  // namespace

void BasePoseTask::Compute(const TaskContext& ctx, const Eigen::Vector3d& desired,
                           const Eigen::Vector3d& desired_rate) noexcept {
  // Control law §11, planar form of §2 on the virtual base joints.
  const ParameterSet& p = ctx.p;
  const double weight = p[ParamId::kBasePoseWeight];
  const double k_t = p[ParamId::kBasePoseStiffnessTranslational];
  const double k_r = p[ParamId::kBasePoseStiffnessRotational];
  const double zeta = p[ParamId::kBasePoseDampingRatio];
  const double d_t = 2.0 * zeta * std::sqrt(k_t * p[ParamId::kBaseMassTranslational]);
  const double d_r = 2.0 * zeta * std::sqrt(k_r * p[ParamId::kBaseInertiaRotational]);
  const Eigen::Vector2d dxy(ctx.q(base_[0]) - desired(0), ctx.q(base_[1]) - desired(1));
  // Translational spring saturated at max_force for far goals, like the TCP springs: a potential
  // with bounded gradient, linear beyond r = f_max / k_t, so the obstacle repulsion outplays it.
  Eigen::Vector2d f = -k_t * dxy;
  const double r = dxy.norm();
  double v_t = 0.5 * k_t * r * r;
  const double f_max = p[ParamId::kBasePoseMaxForce];
  if (f.norm() > f_max) {
    f *= f_max / f.norm();
    v_t = f_max * r - 0.5 * f_max * f_max / k_t;
  }
  tau_.setZero();
  for (int a = 0; a < 2; ++a) {
    const int i = base_[a];
    tau_(i) = weight * (f(a) - d_t * (ctx.v(i) - desired_rate(a)));
  }
  const int i = base_[2];
  const double dtheta = WrapAngle(desired(2) - ctx.q(i));
  tau_(i) = weight * (k_r * std::sin(dtheta) - d_r * (ctx.v(i) - desired_rate(2)));
  energy_ = weight * (v_t + k_r * (1.0 - std::cos(dtheta)));
  const auto v = ctx.measured_v();
  spring_power_ =
      weight * (f.dot(Eigen::Vector2d(v(base_[0]), v(base_[1]))) + k_r * std::sin(dtheta) * v(i));
  report_.torque_norm = tau_.norm();
  report_.active = weight > 0.0 && (k_t > 0.0 || k_r > 0.0);
}

}  // namespace rwbc::core
