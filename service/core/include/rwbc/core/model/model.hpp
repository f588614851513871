#pragma once
/// \file
/// The immutable kinematic and inertial model of a robot, built once from URDF.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rwbc::core {

/// Joint kinds the model supports. Floating and planar URDF joints are rejected.
enum class JointType { kRevolute, kContinuous, kPrismatic, kFixed };

/// What to do with URDF `<mimic>` joints.
enum class MimicMode {
  kCoupled,      ///< q_joint = multiplier * q_source + offset (the joint is not a coordinate).
  kIndependent,  ///< the mimic joint is an independent coordinate (as MuJoCo treats it).
};

/// One term of a linear coupling: `multiplier * q[source]`.
struct CouplingTerm {
  std::string source;      ///< name of an independent (uncoupled, unlocked) joint
  double multiplier{1.0};  ///< dimensionless (rad/rad or m/m)
};

/// A joint whose position is a linear function of other joints:
/// q_joint = offset + Σ terms[i].multiplier * q[terms[i].source]. Generalises URDF mimic
/// (e.g. Justin's torso q3 = −q1 − q2).
struct JointCoupling {
  std::string joint;
  std::vector<CouplingTerm> terms;
  double offset{0.0};  ///< rad or m
};

/// A movable URDF joint that the model treats as fixed at `position`.
struct LockedJoint {
  std::string joint;
  double position{0.0};  ///< rad or m
};

/// Options for building a model from URDF.
struct ModelOptions {
  Eigen::Vector3d gravity_W{0.0, 0.0, -9.81};  ///< gravity in world coordinates, m/s²
  MimicMode mimic{MimicMode::kCoupled};
  std::vector<JointCoupling> couplings;    ///< couplings beyond URDF mimic
  std::vector<LockedJoint> locked_joints;  ///< joints treated as fixed
};

/// Thrown when a URDF or model option cannot be modelled; the message names the link or joint.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The rigid-body model: a kinematic tree of bodies, each attached to its parent by one
/// one-DOF "tree joint"; fixed URDF links are merged into the body they are rigidly attached to
/// and remain available as frames. The generalised coordinates q (size nv()) are the
/// independent tree joints; coupled tree joints are linear functions of them.
///
/// Index conventions: body 0 is the root (fixed to the world); body b ≥ 1 is moved by tree
/// joint b (so tree-joint and body indices coincide); parent(b) < b.
class Model {
 public:
  /// A spatial inertia in compact form: mass, centre of mass and rotational inertia about the
  /// centre of mass, both in the body frame.
  struct Inertia {
    double mass{0.0};                                        ///< kg
    Eigen::Vector3d com_B{Eigen::Vector3d::Zero()};          ///< m
    Eigen::Matrix3d inertia_com_B{Eigen::Matrix3d::Zero()};  ///< kg m² about the com
  };

  /// A term of the map from coordinates to a tree joint's position.
  struct TreeTerm {
    int coordinate{-1};
    double multiplier{1.0};
  };

  /// A frame rigidly attached to a body (every URDF link is one).
  struct Frame {
    std::string name;
    int body{0};
    Eigen::Isometry3d X_BF{Eigen::Isometry3d::Identity()};  ///< frame in its body's frame
  };

  /// Builds a model from a URDF file. Throws ModelError naming the offending link or joint.
  static Model FromUrdfFile(const std::string& path, const ModelOptions& options = {});
  /// Builds a model from URDF text. Throws ModelError naming the offending link or joint.
  static Model FromUrdfString(const std::string& urdf_xml, const ModelOptions& options = {});

  /// Number of generalised coordinates (= velocity dimension).
  [[nodiscard]] int nv() const { return static_cast<int>(coordinate_names_.size()); }
  /// Number of bodies including the root.
  [[nodiscard]] int num_bodies() const { return static_cast<int>(body_names_.size()); }
  [[nodiscard]] int num_frames() const { return static_cast<int>(frames_.size()); }

  [[nodiscard]] const std::string& robot_name() const { return robot_name_; }
  [[nodiscard]] const std::vector<std::string>& coordinate_names() const {
    return coordinate_names_;
  }
  [[nodiscard]] JointType coordinate_type(int k) const { return coordinate_types_[k]; }
  /// Tree joint (= body) that coordinate k moves directly.
  [[nodiscard]] int coordinate_body(int k) const { return coordinate_bodies_[k]; }
  /// Position limits per coordinate, rad or m (±inf for continuous joints).
  [[nodiscard]] const Eigen::VectorXd& lower_limits() const { return lower_; }
  [[nodiscard]] const Eigen::VectorXd& upper_limits() const { return upper_; }
  /// Velocity limits per coordinate, rad/s or m/s.
  [[nodiscard]] const Eigen::VectorXd& velocity_limits() const { return velocity_limit_; }
  /// Effort limits per coordinate, Nm or N.
  [[nodiscard]] const Eigen::VectorXd& effort_limits() const { return effort_limit_; }

  /// Coordinate index of an independent joint, or nullopt.
  [[nodiscard]] std::optional<int> FindCoordinate(std::string_view joint_name) const;
  /// Coordinate index of an independent joint; throws ModelError if unknown.
  [[nodiscard]] int CoordinateIndex(std::string_view joint_name) const;
  /// Frame index of a link name, or nullopt.
  [[nodiscard]] std::optional<int> FindFrame(std::string_view frame_name) const;
  /// Frame index of a link name; throws ModelError if unknown.
  [[nodiscard]] int FrameIndex(std::string_view frame_name) const;

  [[nodiscard]] const Frame& frame(int f) const { return frames_[f]; }
  [[nodiscard]] const std::vector<Frame>& frames() const { return frames_; }
  [[nodiscard]] const std::string& body_name(int b) const { return body_names_[b]; }
  [[nodiscard]] int parent(int b) const { return parent_[b]; }
  /// Type of tree joint b (b ≥ 1): kRevolute, kContinuous or kPrismatic.
  [[nodiscard]] JointType tree_joint_type(int b) const { return tree_type_[b]; }
  [[nodiscard]] const std::string& tree_joint_name(int b) const { return tree_joint_names_[b]; }
  /// Placement of tree joint b in its parent body's frame at q = 0.
  [[nodiscard]] const Eigen::Isometry3d& tree_joint_placement(int b) const { return X_PJ_[b]; }
  /// Unit joint axis in the joint (= child body) frame.
  [[nodiscard]] const Eigen::Vector3d& tree_joint_axis(int b) const { return axis_[b]; }
  [[nodiscard]] const Inertia& body_inertia(int b) const { return inertia_[b]; }
  /// Terms mapping coordinates to tree joint b: q_tree[b] = offset + Σ multiplier q[coordinate].
  [[nodiscard]] const std::vector<TreeTerm>& tree_terms(int b) const { return tree_terms_[b]; }
  [[nodiscard]] double tree_offset(int b) const { return tree_offset_[b]; }
  /// The coordinate k when tree joint b moves with it alone (q̇_tree[b] = q̇[k]), else −1.
  [[nodiscard]] int tree_coordinate(int b) const { return tree_coordinate_[b]; }
  /// Nearest ancestor coordinate of coordinate k in the tree (−1 at the root): the sparsity
  /// pattern of M(q) that the tree factorisation uses.
  [[nodiscard]] int coordinate_parent(int k) const { return coordinate_parent_[k]; }
  /// True if M(q) has the tree's sparsity pattern (every coupling refers only to ancestors of the
  /// coupled joint), so FactorizeMassMatrix can use the O(n·depth²) tree factorisation.
  [[nodiscard]] bool has_tree_sparse_mass_matrix() const { return tree_sparse_; }
  /// True if body a is b or an ancestor of b.
  [[nodiscard]] bool IsAncestor(int a, int b) const;

  [[nodiscard]] const Eigen::Vector3d& gravity_W() const { return gravity_W_; }
  [[nodiscard]] double total_mass() const { return total_mass_; }
  /// Non-fatal findings while loading (e.g. an inertia violating the triangle inequality).
  [[nodiscard]] const std::vector<std::string>& warnings() const { return warnings_; }
  /// URDF position limits {lower, upper} of a joint that ModelOptions::locked_joints locked (the
  /// controller's model holds it still, the robot moves it: legs, steering), or nullopt.
  [[nodiscard]] std::optional<std::pair<double, double>> LockedJointLimits(
      std::string_view joint_name) const;

 private:
  friend class ModelBuilder;
  Model() = default;

  std::string robot_name_;
  // Per body (index 0 = root).
  std::vector<std::string> body_names_;
  std::vector<int> parent_;
  std::vector<JointType> tree_type_;
  std::vector<std::string> tree_joint_names_;
  std::vector<Eigen::Isometry3d> X_PJ_;
  std::vector<Eigen::Vector3d> axis_;
  std::vector<Inertia> inertia_;
  std::vector<std::vector<TreeTerm>> tree_terms_;
  std::vector<double> tree_offset_;
  std::vector<int> tree_coordinate_;
  std::vector<int> subtree_end_;  // bodies [b, subtree_end_[b]) form b's subtree (DFS order)
  // Per coordinate.
  std::vector<std::string> coordinate_names_;
  std::vector<JointType> coordinate_types_;
  std::vector<int> coordinate_bodies_;
  std::vector<int> coordinate_parent_;
  bool tree_sparse_{true};
  Eigen::VectorXd lower_, upper_, velocity_limit_, effort_limit_;
  // Frames.
  std::vector<Frame> frames_;

  Eigen::Vector3d gravity_W_{0.0, 0.0, -9.81};
  double total_mass_{0.0};
  std::vector<std::string> warnings_;
  std::vector<std::pair<std::string, std::pair<double, double>>> locked_limits_;
};

}  // namespace rwbc::core
