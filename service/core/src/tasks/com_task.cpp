#include "rwbc/core/tasks/com_task.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

#include "rwbc/core/model/algorithms.hpp"

namespace rwbc::core {

ComTask::ComTask(const NullSpaceTaskSetup& setup)
    : NullSpaceTask(setup.model.nv()),
      base_(setup.base),
      mask_(setup.torque_mask),
      JT_(Eigen::Matrix<double, Eigen::Dynamic, 2>::Zero(setup.model.nv(), 2)),
      Minv_JT_(JT_) {
  for (int b : base_) {
    if (b >= 0) mask_(b) = 0.0;
  }
  // The base body: the tree joint that carries the base's θ coordinate.
  const Model& model = setup.model;
  int base_body = 0;
  for (int b = 1; b < model.num_bodies() && base_[2] >= 0; ++b) {
    for (const Model::TreeTerm& t : model.tree_terms(b)) {
      if (t.coordinate == base_[2]) base_body = b;
    }
  }
  std::vector<bool> carried(static_cast<std::size_t>(model.num_bodies()), base_body == 0);
  carried[static_cast<std::size_t>(base_body)] = true;
  for (int b = base_body + 1; b < model.num_bodies(); ++b) {
    carried[static_cast<std::size_t>(b)] = carried[static_cast<std::size_t>(model.parent(b))];
  }
  for (int b = 1; b < model.num_bodies(); ++b) {
    const double m = model.body_inertia(b).mass;
    if (!carried[static_cast<std::size_t>(b)] || !(m > 0.0)) continue;
    bodies_.push_back(b);
    mass_ += m;
  }
  if (!(mass_ > 0.0)) throw std::invalid_argument("com task: the robot has no mass on its base");
}

std::unique_ptr<NullSpaceTask> ComTask::Make(const NullSpaceTaskSetup& setup) {
  return std::make_unique<ComTask>(setup);
}

void ComTask::Kinematics(const TaskContext& ctx) noexcept {
  const Model& model = ctx.model;
  const Workspace& ws = ctx.ws;
  const bool has_base = base_[0] >= 0;
  const double theta = has_base ? ctx.q(base_[2]) : 0.0;
  const Eigen::Vector3d x_B(std::cos(theta), std::sin(theta), 0.0);  // base axes in the world
  const Eigen::Vector3d y_B(-std::sin(theta), std::cos(theta), 0.0);
  Eigen::Vector3d h_W = Eigen::Vector3d::Zero();
  for (int b : bodies_) h_W += ws.h_W[b];
  const Eigen::Vector3d c_W = h_W / mass_;
  const Eigen::Vector3d p_base =
      has_base ? Eigen::Vector3d(ctx.q(base_[0]), ctx.q(base_[1]), 0.0) : Eigen::Vector3d::Zero();
  c_B_ = {x_B.dot(c_W - p_base), y_B.dot(c_W - p_base)};
  JT_.setZero();
  for (int b : bodies_) {
    const double m = ws.mass[b];
    const Eigen::Vector3d c_b = ws.h_W[b] / m;
    AddProjectedPointJacobian(model, ws, b, c_b, x_B, m / mass_, JT_.col(0));
    AddProjectedPointJacobian(model, ws, b, c_b, y_B, m / mass_, JT_.col(1));
  }
  JT_.array().colwise() *= mask_.array();
}

void ComTask::Activate(const TaskContext& ctx) noexcept {
  Kinematics(ctx);
  c_ref_ = c_B_;
}

void ComTask::Compute(const TaskContext& ctx) noexcept {
  const double w = ctx.p[ParamId::kComWeight];
  if (w == 0.0) {  // off (the default): no cost in the cycle
    tau_.setZero();
    energy_ = 0.0;
    spring_power_ = 0.0;
    report_ = TaskReport{};
    return;
  }
  Kinematics(ctx);
  const double k = ctx.p[ParamId::kComStiffness];
  const double zeta = ctx.p[ParamId::kComDampingRatio];
  const double f_max = ctx.p[ParamId::kComMaxForce];
  const Eigen::Vector2d e = c_B_ - c_ref_;
  Eigen::Vector2d f_spring = -k * e;
  const double f = f_spring.norm();
  const bool saturated = f > f_max;
  if (saturated) f_spring *= f_max / f;
  // Λ^{1/2} = (J M̃⁻¹ Jᵀ)^{-1/2}, eigenvalues of the inverse inertia bounded away from 0.
  Minv_JT_ = JT_;
  ctx.Mt_llt.solveInPlace(Minv_JT_);
  const Eigen::Matrix2d Lambda_inv = JT_.transpose() * Minv_JT_;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(Lambda_inv);
  const Eigen::Vector2d mu = eig.eigenvalues().cwiseMax(1e-9);
  const Eigen::Matrix2d Lambda_sqrt = eig.eigenvectors() *
                                      mu.cwiseSqrt().cwiseInverse().asDiagonal() *
                                      eig.eigenvectors().transpose();
  const Eigen::Matrix2d D = 2.0 * zeta * std::sqrt(k) * Lambda_sqrt;
  const Eigen::Vector2d c_dot = JT_.transpose() * ctx.v;
  const Eigen::Vector2d force = f_spring - D * c_dot;
  tau_.noalias() = w * (JT_ * force);
  // The spring's energy (quadratic up to F_max, linear beyond) and its power on the measured q̇.
  const double en = e.norm();
  const double e_sat = k > 0.0 ? f_max / k : 0.0;
  energy_ = w * (saturated ? f_max * (en - 0.5 * e_sat) : 0.5 * k * en * en);
  spring_power_ = w * f_spring.dot(JT_.transpose() * ctx.measured_v());
  report_ = TaskReport{tau_.norm(), w > 0.0 && k > 0.0};
}

}  // namespace rwbc::core
