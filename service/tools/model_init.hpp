#pragma once
/// \file
/// `rwbc-model init`: a starter robot package derived from a URDF (service.yaml, model.yaml,
/// collision.yaml, controller.yaml, plant.yaml), every derived value with a comment saying how it
/// was derived. DeriveStarterPackage does the analysis on rwbc's own model (forward kinematics,
/// masses, Jacobians) and the URDF's collision geometry; WriteStarterPackage writes the files.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "rwbc/core/collision/collision_model.hpp"

namespace rwbc::tools {

/// One `--tcp NAME=FRAME`.
struct InitTcp {
  std::string name;   ///< "right" or "left" (the controller's two TCP slots)
  std::string frame;  ///< a link of the URDF
};

/// What init is asked for.
struct InitOptions {
  std::string urdf;                  ///< the URDF path as the user gave it
  std::vector<InitTcp> tcps;         ///< 1 or 2 TCPs
  int samples{2000};                 ///< random configurations for the exclusions and m0
  std::uint32_t seed{1};             ///< of the std::mt19937 that draws them
  double activation_distance{0.15};  ///< m, d0 of the self-collision task (its default)
};

/// \return the problem with `--tcp` text \p text, or "" (then \p out is set).
std::string ParseTcpOption(const std::string& text, InitTcp& out);

/// An arm found from a TCP frame.
struct DerivedArm {
  std::string name;                      ///< the TCP's name
  std::string frame;                     ///< the TCP frame
  std::string branch_body;               ///< the first body above the TCP with several children
  std::vector<std::string> joints;       ///< independent joints, branch body to TCP
  std::vector<std::string> hand_joints;  ///< independent joints below the TCP's body
  double hand_mass_kg{0.0};              ///< mass below the TCP's body
  double reflected_mass_kg{0.0};  ///< smallest eigenvalue of (J_v M_arm⁻¹ J_vᵀ)⁻¹, start pose
  double reflected_inertia{0.0};        ///< kg m², same for the rotational rows
  double stiffness_translational{0.0};  ///< N/m
  double stiffness_rotational{0.0};     ///< Nm/rad
  double m_quantile15{0.0};  ///< manipulability 15 % quantile over the samples (0: no task)
  double m_median{0.0};      ///< median over the samples
  double m_zero{0.0};        ///< at q = 0 (clamped)
  double m_start{0.0};       ///< at the start pose
  bool start_moved{false};   ///< the start pose of this arm is a sample, not q = 0
};

/// A steer/drive module of the base.
struct DerivedWheelModule {
  std::string name;
  std::string leg_joint;                                ///< "" if no prismatic joint carries it
  std::string steer_joint;                              ///< about the vertical
  std::vector<std::string> wheel_joints;                ///< continuous, about a horizontal axis
  Eigen::Vector2d nominal_xy{Eigen::Vector2d::Zero()};  ///< m, platform frame, q = 0
  double wheel_radius{0.0};                             ///< m
  std::string radius_how;                               ///< where the radius came from
  /// The controller takes one wheel on a leg per module.
  [[nodiscard]] bool Supported() const { return wheel_joints.size() == 1 && !leg_joint.empty(); }
};

/// A hull and how it was made.
struct DerivedHull {
  core::CollisionHull hull;
  std::string how;
};

/// An excluded hull pair and why.
struct ExcludedPair {
  std::string a;
  std::string b;
  std::string why;
};

/// A value of the start pose.
struct StartValue {
  std::string joint;
  double position{0.0};
  std::string how;
};

/// Everything init derived.
struct StarterPackage {
  std::string urdf_as_given;
  std::string urdf_for_service;  ///< absolute, or as given when it contains ${...}
  std::string robot_name;
  InitOptions options;
  std::vector<DerivedArm> arms;
  std::array<std::string, 3> base_joints{};  ///< x, y, θ; all "" = fixed base
  std::string platform_body;                 ///< the body base_wheels' nominal_xy is in
  std::vector<DerivedWheelModule> wheels;
  std::vector<std::pair<std::string, std::string>> mimic_joints;  ///< joint, its source
  std::vector<std::string> locked_joints;                         ///< wheel module joints
  std::vector<DerivedHull> hulls;
  std::vector<ExcludedPair> excluded;
  std::vector<std::string> arm_hulls;
  std::vector<std::string> base_hulls;
  bool floor{true};
  std::string floor_how;
  std::vector<StartValue> start;         ///< nonzero start positions only
  double manipulability_threshold{0.0};  ///< 0: no arm has the task
  double end_stop_torque{0.0};           ///< Nm
  std::string end_stop_how;
  double reach_m{0.0};  ///< goals.max_distance_m
};

/// Derives the package; `${NAME}` in the URDF path is the environment variable NAME (kept so in
/// service.yaml). \throws std::runtime_error naming the option, frame or file at fault (a TCP
/// frame not in the URDF, a TCP name the controller has no slot for, a URDF the model cannot
/// load, an unset variable).
StarterPackage DeriveStarterPackage(const InitOptions& options);

/// Writes the five files into \p dir (created if needed). \throws std::runtime_error.
void WriteStarterPackage(const StarterPackage& package, const std::string& dir);

/// One-line summary per derived item (what `rwbc-model init` prints).
std::string Summary(const StarterPackage& package);

}  // namespace rwbc::tools
