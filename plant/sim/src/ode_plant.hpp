#pragma once
// The state of the ODE backend (PlantSim::Impl), shared by its construction stages
// (ode_build.cpp) and its step stages (plant_sim.cpp). Engine-independent parts live in
// link_groups, steering, command_check and torque_sensor.
#include <ode/ode.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "link_groups.hpp"
#include "ode_library.hpp"
#include "rwbc/plant_sim/plant_sim.hpp"
#include "steering.hpp"

namespace rwbc::plant_sim {
namespace detail {

constexpr double kPi = 3.14159265358979323846;
constexpr int kStaticBody = 0;  // body index 0 is the world-fixed root group

inline void ToOde(const Eigen::Matrix3d& R, dMatrix3 out) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out[i * 4 + j] = R(i, j);
    }
    out[i * 4 + 3] = 0.0;
  }
}

inline Eigen::Matrix3d FromOdeRotation(const dReal* R) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out(i, j) = R[i * 4 + j];
    }
  }
  return out;
}

inline Eigen::Vector3d FromOde(const dReal* v) { return {v[0], v[1], v[2]}; }

struct UrdfRobot;  // the parsed URDF during construction (ode_build.cpp)

}  // namespace detail

struct PlantSim::Impl {
  struct Link {
    std::string name;
    int body{detail::kStaticBody};
    Eigen::Isometry3d X_BL{Eigen::Isometry3d::Identity()};  // link frame in its body's frame
  };
  struct Body : detail::RigidBody {
    dBodyID id{nullptr};
    bool no_floor{false};  // platform, wheel modules, virtual chain
  };
  struct Joint {
    std::string name;
    JointKind kind{JointKind::kTorque};
    dJointID id{nullptr};
    bool prismatic{false};
    bool continuous{false};
    int child_body{-1};
    int parent_body{-1};
    int child_link{-1};
    double q0{0.0};
    double lower{-dInfinity};
    double upper{dInfinity};
    double effort{0.0};
    double velocity_limit{0.0};
    dJointFeedback feedback{};
    double raw_prev{0.0};
    double unwrapped{0.0};
    double q{0.0};
    double qd{0.0};
    double tau_applied{0.0};
    double stop_lo{-dInfinity};  // ODE stops, in ODE's (q − q0) coordinates
    double stop_hi{dInfinity};
    double motor_vel{0.0};
    double motor_fmax{0.0};
    double motor_direct{0.0};  // motor torque ODE applies outside the feedback (see Step)
  };
  struct Geom {
    dGeomID id{nullptr};
    int link{-1};          // robot link, or -1
    int world_object{-1};  // index into config.world_objects, or -1 (with link -1: floor)
    int body{detail::kStaticBody};
  };
  // A coupling q_joint = offset + Σ m q_source. Parallel hinges in one chain with multipliers ∓1
  // (a rigid relative rotation, Justin's torso) are held by an angular motor across the chain
  // (id); any other (a URDF mimic, such as the Panda's second finger: a sibling slider) is a
  // follower: the coupled joint's own motor drives it to its target (id null).
  struct CouplingMotor {
    dJointID id{nullptr};
    int joint{-1};
    std::vector<std::pair<int, double>> terms;
    double offset{0.0};
  };
  struct PositionServo {
    int joint{-1};
    double gain{0.0};
  };
  // A wheel module: its joints and its steering state (refreshed by UpdateModules).
  struct Module : detail::ModuleState {
    int leg{-1};
    int steer{-1};
    int wheel{-1};
  };
  // A kinematic copy of a body (pose and velocity copied every step) that stands in for it as
  // the parent of one joint: the joint's subtree then forms its own ODE island (ODE joins
  // islands through kinematic bodies too), so dWorldStep factorises several small matrices
  // instead of one large one.
  struct Proxy {
    dBodyID id{nullptr};
    int mirror_body{-1};
  };
  // A subtree simulated on a proxy of its dynamic parent (PlantConfig::decoupled_joints): the
  // parent carries the subtree's mass rigidly at its initial pose; the gravity moment of the
  // subtree's actual pose replaces the reference one every step.
  struct DecoupledBody {
    int body{-1};                                        // a body of the subtree
    int parent_body{-1};                                 // the parent that carries its mass
    double mass{0.0};                                    // kg
    Eigen::Vector3d com_ref_B{Eigen::Vector3d::Zero()};  // its com in the parent's body frame
  };
  struct ActiveDisturbance {
    int link{-1};
    Eigen::Vector3d force_W{Eigen::Vector3d::Zero()};
    Eigen::Vector3d torque_W{Eigen::Vector3d::Zero()};
    Eigen::Vector3d point_L{Eigen::Vector3d::Zero()};
    std::int64_t steps_left{0};
  };

  detail::OdeLibrary ode;  // first member: outlives every ODE object below
  dWorldID world{nullptr};
  dSpaceID space{nullptr};
  dJointGroupID contact_group{nullptr};
  std::vector<Link> links;
  std::map<std::string, int, std::less<>> link_index;
  std::vector<Body> bodies;
  std::vector<Joint> joints;  // movable, URDF text order
  std::map<std::string, int, std::less<>> joint_index;
  std::vector<Geom> geoms;
  std::vector<char> excluded_pairs;  // bodies × bodies
  std::vector<CouplingMotor> couplings;
  std::vector<PositionServo> servos;
  std::vector<Module> modules;
  std::vector<ActiveDisturbance> disturbances;
  std::vector<Proxy> proxies;
  std::vector<DecoupledBody> decoupled;
  Eigen::Vector3d gravity_W{Eigen::Vector3d::Zero()};
  std::array<int, 3> base_joints{-1, -1, -1};
  int platform_body{detail::kStaticBody};
  int platform_link{0};
  std::vector<dContact> contact_buffer;
  std::vector<ContactInfo>* contacts_out{nullptr};
  detail::OdeStepContext step_context;  // the step being solved (ODE's messages name it)
  const PlantConfig* plant_config{nullptr};
  double contact_mu{0.8};
  bool self_collision{true};
  Eigen::VectorXd position_cmd;
  Eigen::Vector3d odometry{Eigen::Vector3d::Zero()};

  Impl() = default;
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  Impl(Impl&&) = delete;
  Impl& operator=(Impl&&) = delete;

  [[nodiscard]] bool has_base() const { return base_joints[0] >= 0; }

  // ---- construction stages, in order (ode_build.cpp)
  void AddMovableJoints(const detail::UrdfRobot& robot, const PlantConfig& cfg);
  void SetInitialPositions(const PlantConfig& cfg);
  void AssignBaseJoints(const PlantConfig& cfg);
  void AssignServos(const PlantConfig& cfg);
  void AssignWheelModules(const PlantConfig& cfg);
  void AssignCoupledJoints(const PlantConfig& cfg);
  void WalkLinks(detail::UrdfRobot& robot);
  void GroupBodies(detail::UrdfRobot& robot, const PlantConfig& cfg,
                   std::vector<std::string>& warnings);
  [[nodiscard]] std::vector<int> DecoupleSubtrees(detail::UrdfRobot& robot, const PlantConfig& cfg);
  void FinishBodies(const detail::UrdfRobot& robot);
  void CreateWorld(const PlantConfig& cfg);
  void CreateBodies(const detail::UrdfRobot& robot);
  [[nodiscard]] std::vector<dBodyID> CreateProxies(const PlantConfig& cfg,
                                                   std::vector<int> proxied_joints);
  void CreateJoints(const detail::UrdfRobot& robot, const std::vector<dBodyID>& parent_ids,
                    std::vector<std::string>& warnings);
  void CreateCouplings(const PlantConfig& cfg, std::vector<std::string>& warnings);
  void MarkBaseBodies(const PlantConfig& cfg);
  void AddWorldGeometry(const PlantConfig& cfg);
  void AddLinkGeometry(const detail::UrdfRobot& robot, const PlantConfig& cfg);
  void ExcludeCollisionPairs(std::vector<std::string>& warnings);
  void InitialReadout(SensorReadout& sensors, GroundTruth& truth);

  // ---- construction helpers (ode_build.cpp)
  [[nodiscard]] int RequireJoint(const std::string& name, const std::string& where) const;
  void AssignRole(int j, JointKind kind, const std::string& where);
  void CreateJoint(Joint& j, const Eigen::Isometry3d& X_WJ, const Eigen::Vector3d& axis_W,
                   dBodyID parent, std::vector<std::string>& warnings);
  [[nodiscard]] CouplingMotor CheckCoupling(const Coupling& c, const std::string& where) const;
  [[nodiscard]] bool RigidRotation(const CouplingMotor& motor) const;
  [[nodiscard]] int CouplingChainTop(const CouplingMotor& motor) const;
  void AddGeom(dGeomID id, int link, int world_object, int body, const Eigen::Isometry3d& X);
  void AddFallbackCapsule(const detail::UrdfRobot& robot, int l, const PlantConfig& cfg);

  // ---- step stages, in order (plant_sim.cpp)
  void ActuateTorqueJoints(const ActuatorInput& input, bool brake, double brake_fraction);
  void ServoPositionJoints(const ActuatorInput& input, bool brake);
  void HoldCouplings(double gain_per_s, double max_torque);
  void DriveWheelModules(const ActuatorInput& input, const Eigen::Vector3d& nu_cmd, bool brake);
  void DrivePlatform(const Eigen::Vector3d& nu_cmd, bool brake, const OdeConfig& ode_config);
  void ApplyDisturbances();
  void FindContacts(std::vector<ContactInfo>& contacts);
  void RecordMotorsOnStops();
  void Integrate(const PlantConfig& cfg);
  void ReadSensors(SensorReadout& sensors, bool brake, double dt);
  void ReadOdometry(SensorReadout& sensors, const Eigen::Vector3d& nu_cmd, double dt);
  void ReadGroundTruth(GroundTruth& truth) const;

  // ---- state access and ODE helpers (plant_sim.cpp)
  [[nodiscard]] Eigen::Isometry3d BodyPose(int b) const;
  [[nodiscard]] Eigen::Isometry3d LinkPose(int l) const {
    return BodyPose(links[l].body) * links[l].X_BL;
  }
  [[nodiscard]] dBodyID BodyId(int b) const { return bodies[b].id; }
  [[nodiscard]] Eigen::Vector3d JointAxisW(const Joint& j) const;
  void SetMotor(Joint& j, double vel, double fmax);
  void ReadJoints();
  [[nodiscard]] double ConstraintTorque(const Joint& j) const;
  void UpdateModules();
  [[nodiscard]] Eigen::Vector3d FitPlatformVelocity() const;
  void SetKinematicBaseVelocity(const Eigen::Vector3d& rates);
  void SyncProxies();
  void AddDecoupledGravityMoments();
  static void NearCallback(void* data, dGeomID o1, dGeomID o2);
  [[nodiscard]] std::string GeomLabel(const Geom& g) const;
  [[nodiscard]] bool ShouldCollide(const Geom& a, const Geom& b) const;
  void Collide(dGeomID o1, dGeomID o2);
};

}  // namespace rwbc::plant_sim
