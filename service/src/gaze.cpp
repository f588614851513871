#include "rwbc/service/gaze.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rwbc::service {

GazeSolver::GazeSolver(const core::Model& model, const GazeConfig& config) : config_(config) {
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string key =
        std::string("gaze.joints[") + std::to_string(i) + "] = '" + config.joints[i] + "'";
    const auto k = model.FindCoordinate(config.joints[i]);
    if (!k) throw std::invalid_argument(key + ": not an independent joint of the model");
    const int b = model.coordinate_body(*k);
    const auto type = model.tree_joint_type(b);
    if (type != core::JointType::kRevolute && type != core::JointType::kContinuous) {
      throw std::invalid_argument(key + ": expected a revolute joint");
    }
    const auto& terms = model.tree_terms(b);
    if (terms.size() != 1 || terms[0].coordinate != *k || terms[0].multiplier != 1.0 ||
        model.tree_offset(b) != 0.0) {
      throw std::invalid_argument(key + ": expected a joint that is its own coordinate");
    }
    coordinate_[i] = *k;
    body_[i] = b;
    lower_[i] = model.lower_limits()(*k);
    upper_[i] = model.upper_limits()(*k);
  }
  if (model.parent(body_[1]) != body_[0]) {
    throw std::invalid_argument("gaze.joints: '" + config.joints[1] +
                                "' must move the body right after '" + config.joints[0] + "'");
  }
  parent_body_ = model.parent(body_[0]);
  const auto f = model.FindFrame(config.frame);
  if (!f) throw std::invalid_argument("gaze.frame = '" + config.frame + "': not a model frame");
  if (model.frame(*f).body != body_[1]) {
    throw std::invalid_argument("gaze.frame = '" + config.frame + "': not fixed to the body of '" +
                                config.joints[1] + "'");
  }
  X_BF_ = model.frame(*f).X_BF;
  const double n = config.direction_F.norm();
  if (!(n > 1e-9) || !std::isfinite(n)) {
    throw std::invalid_argument("gaze.direction: expected a finite non-zero vector");
  }
  config_.direction_F /= n;
  // The placements are read once here so that Solve touches the model only through these.
  for (std::size_t i = 0; i < 2; ++i) {
    X_PJ_[i] = model.tree_joint_placement(body_[i]);
    axis_[i] = model.tree_joint_axis(body_[i]);
  }
}

void GazeSolver::Ray(const core::Workspace& ws, const std::array<double, 2>& q,
                     Eigen::Vector3d& eye_W, Eigen::Vector3d& dir_W) const noexcept {
  Eigen::Matrix3d R = ws.R_WB[static_cast<std::size_t>(parent_body_)];
  Eigen::Vector3d p = ws.p_WB[static_cast<std::size_t>(parent_body_)];
  for (std::size_t i = 0; i < 2; ++i) {
    p += R * X_PJ_[i].translation();
    R = R * X_PJ_[i].linear() * Eigen::AngleAxisd(q[i], axis_[i]).toRotationMatrix();
  }
  const Eigen::Matrix3d R_WF = R * X_BF_.linear();
  const Eigen::Vector3d p_WF = p + R * X_BF_.translation();
  eye_W = p_WF + R_WF * config_.eye_F;
  dir_W = R_WF * config_.direction_F;
}

double GazeSolver::PointingError(const core::Workspace& ws, const Eigen::Vector3d& target_W,
                                 const std::array<double, 2>& q) const noexcept {
  Eigen::Vector3d eye;
  Eigen::Vector3d dir;
  Ray(ws, q, eye, dir);
  const Eigen::Vector3d u = target_W - eye;
  const double n = u.norm();
  if (!(n > 1e-9)) return M_PI / 2.0;
  return std::acos(std::clamp(dir.dot(u) / n, -1.0, 1.0));
}

GazeSolution GazeSolver::Solve(const core::Workspace& ws, const Eigen::Vector3d& target_W,
                               const std::array<double, 2>& q_start) const noexcept {
  GazeSolution out;
  std::array<double, 2> q = q_start;
  for (std::size_t i = 0; i < 2; ++i) q[i] = std::clamp(q[i], lower_[i], upper_[i]);
  // Residual r(q) = d(q) − u(q) (3-vector, zero when the ray points at the target), Jacobian by
  // central differences: twelve ray evaluations per step of two 3 × 3 products each.
  const auto residual = [&](const std::array<double, 2>& x) {
    Eigen::Vector3d eye;
    Eigen::Vector3d dir;
    Ray(ws, x, eye, dir);
    const Eigen::Vector3d u = target_W - eye;
    const double n = u.norm();
    return Eigen::Vector3d(n > 1e-9 ? Eigen::Vector3d(dir - u / n) : Eigen::Vector3d::Zero());
  };
  constexpr double kStep = 1e-6;
  for (int iteration = 0; iteration < 12; ++iteration) {
    const Eigen::Vector3d r = residual(q);
    if (r.norm() < 1e-9) break;
    Eigen::Matrix<double, 3, 2> J;
    for (std::size_t i = 0; i < 2; ++i) {
      std::array<double, 2> plus = q;
      std::array<double, 2> minus = q;
      plus[i] += kStep;
      minus[i] -= kStep;
      J.col(static_cast<Eigen::Index>(i)) = (residual(plus) - residual(minus)) / (2.0 * kStep);
    }
    const Eigen::Matrix2d A = J.transpose() * J + 1e-9 * Eigen::Matrix2d::Identity();
    const Eigen::Vector2d dq = -A.ldlt().solve(J.transpose() * r);
    // At most 0.5 rad per step (the residual is periodic), then back inside the limits.
    const double scale = std::min(1.0, 0.5 / std::max(dq.norm(), 1e-12));
    for (std::size_t i = 0; i < 2; ++i) {
      q[i] = std::clamp(q[i] + scale * dq(static_cast<Eigen::Index>(i)), lower_[i], upper_[i]);
    }
    if (dq.norm() < 1e-10) break;
  }
  out.q = q;
  for (std::size_t i = 0; i < 2; ++i) {
    out.clamped[i] = q[i] <= lower_[i] + 1e-9 || q[i] >= upper_[i] - 1e-9;
  }
  out.error_rad = PointingError(ws, target_W, q);
  // A limit only counts as clamping when it stops the head from pointing.
  if (out.error_rad < 1e-6) out.clamped = {false, false};
  return out;
}

}  // namespace rwbc::service
