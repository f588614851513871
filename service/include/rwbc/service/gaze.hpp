#pragma once
/// \file
/// Gaze: a target point in the world → pan / tilt references of the head's two neck joints
/// (PostureGoal.gaze_point_m). The two joints and the gaze ray (an eye point and a viewing
/// direction fixed in the head frame) come from service.yaml; the solver works on the model's
/// own joint placements, so it follows the robot's torso and base as they move.

#include <Eigen/Geometry>
#include <array>
#include <string>

#include "rwbc/core/model/algorithms.hpp"
#include "rwbc/core/model/model.hpp"
#include "rwbc/service/config.hpp"

namespace rwbc::service {

/// The result of one solve.
struct GazeSolution {
  std::array<double, 2> q{0.0, 0.0};          ///< pan, tilt references inside the joint limits, rad
  std::array<bool, 2> clamped{false, false};  ///< held at a limit
  double error_rad{0.0};  ///< pointing error the references leave (0 if reachable)
};

/// Pan / tilt for a gaze point by damped Gauss-Newton steps, projected onto the joint limits,
/// on the two neck joints' placements in the model (no closed form needed when the eye is off
/// the axes). Allocation-free after construction.
class GazeSolver {
 public:
  GazeSolver() = default;
  /// Resolves \p config against \p model: two revolute independent joints, the tilt joint's
  /// body a child of the pan joint's body, the frame on the tilt joint's body.
  /// \throws std::invalid_argument naming the key and the reason.
  GazeSolver(const core::Model& model, const GazeConfig& config);

  /// \param ws workspace after ForwardKinematics (only the pan joint's parent body is read)
  /// \param target_W gaze point, world, m
  /// \param q_start initial guess (pan, tilt), rad
  [[nodiscard]] GazeSolution Solve(const core::Workspace& ws, const Eigen::Vector3d& target_W,
                                   const std::array<double, 2>& q_start) const noexcept;

  /// Angle between the head's viewing ray at \p q (pan, tilt) and the direction from its eye
  /// to \p target_W, rad (π/2 if the target is at the eye).
  [[nodiscard]] double PointingError(const core::Workspace& ws, const Eigen::Vector3d& target_W,
                                     const std::array<double, 2>& q) const noexcept;

  /// Model coordinates of pan and tilt.
  [[nodiscard]] const std::array<int, 2>& coordinates() const noexcept { return coordinate_; }
  [[nodiscard]] bool configured() const noexcept { return coordinate_[0] >= 0; }
  [[nodiscard]] const GazeConfig& config() const noexcept { return config_; }

 private:
  /// Eye and direction in world for neck angles \p q.
  void Ray(const core::Workspace& ws, const std::array<double, 2>& q, Eigen::Vector3d& eye_W,
           Eigen::Vector3d& dir_W) const noexcept;

  GazeConfig config_;
  std::array<int, 2> coordinate_{-1, -1};
  std::array<int, 2> body_{-1, -1};
  int parent_body_{-1};
  std::array<double, 2> lower_{0.0, 0.0};
  std::array<double, 2> upper_{0.0, 0.0};
  Eigen::Isometry3d X_BF_{Eigen::Isometry3d::Identity()};  ///< frame in the tilt body
  std::array<Eigen::Isometry3d, 2> X_PJ_{Eigen::Isometry3d::Identity(),
                                         Eigen::Isometry3d::Identity()};
  std::array<Eigen::Vector3d, 2> axis_{Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()};
};

}  // namespace rwbc::service
