# rwbc-plant configuration for the Justin-like robot (read by plant/src/plant_yaml.cpp; every key
# is optional, defaults in rwbc::plant_sim::PlantConfig / rwbc::plant::PlantProcessConfig; unknown
# keys are errors). Units SI. The couplings, the position-controlled neck and the wheel modules
# come from model.yaml (--model); this file holds physics, world, initial pose and clock.

robot_name: justin

# Physics. worldstep (exact LCP, O(rows^3) per island) with the fingers decoupled below costs
# ~0.18 ms/step here, less than quickstep(50) (~0.26 ms, SOR, approximate: gravity hold drifts,
# static torques off); without decoupled_joints worldstep takes ~1.2 ms (tests/bench/bench_plant).
time_step_s: 0.001
solver:
  type: worldstep        # worldstep | quickstep
  iterations: 50         # quickstep SOR iterations (unused by worldstep)
  erp: 0.2
  cfm: 1.0e-10
gravity_m_per_s2: [0.0, 0.0, -9.81]
seed: 1                  # ODE's random generator (quickstep's row order): runs are repeatable

floor: true              # plane z = 0
contacts: {mu: 0.8, max_per_pair: 4, self_collision: true}

# Static world. For the reach experiment: a table in front of the robot with a box on it, out of
# reach in the zero pose (the arms reach at most ~1.0 m from the shoulders, which sit at x = 0;
# the table's near edge is at x = 1.30 m, the box at x = 1.45 m): the base has to drive first.
# Poses: position of the object's centre and roll-pitch-yaw (URDF convention), world frame; the
# robot's base starts at the world origin facing +x.
world_objects:
  - {name: table, shape: box, size_m: [0.80, 1.20, 0.72], position_m: [1.70, 0.0, 0.36]}
  - {name: box, shape: box, size_m: [0.08, 0.08, 0.08], position_m: [1.45, 0.0, 0.76]}

# Initial joint positions (rad or m); joints not listed start at 0. torso_joint_4 follows
# the coupling of model.yaml (q4 = -q2 - q3). A pose with bent elbows, no contacts.
initial_positions:
  torso_joint_1: 0.2
  torso_joint_2: 0.3
  torso_joint_3: 0.6
  torso_joint_4: -0.9
  right_arm_joint_1: 0.3
  right_arm_joint_2: 0.5
  right_arm_joint_4: 1.0
  right_arm_joint_6: 0.4
  left_arm_joint_1: -0.3
  left_arm_joint_2: 0.5
  left_arm_joint_4: 1.0
  left_arm_joint_6: -0.4
  neck_joint_2: 0.2

# Each finger (a chain of three 0.1 kg links) is simulated on a kinematic copy of its hand, an
# ODE island of its own; the hand carries the fingers' mass as if rigid, with the gravity moment
# of their actual pose (see rwbc::plant_sim::PlantConfig::decoupled_joints for what is lost).
decoupled_joints:
  - right_hand_finger_1_joint_1
  - right_hand_finger_2_joint_1
  - right_hand_finger_3_joint_1
  - right_hand_finger_4_joint_1
  - left_hand_finger_1_joint_1
  - left_hand_finger_2_joint_1
  - left_hand_finger_3_joint_1
  - left_hand_finger_4_joint_1

# Brake: every joint held by an ODE velocity motor (target 0) with this fraction of its URDF
# effort limit as maximum torque -- implicit damping, stable at any gain; the base stops.
brake: {torque_fraction: 1.0}

position_servo_gain_per_s: 40.0   # neck servo: motor velocity = gain * (q_cmd - q)
coupling: {gain_per_s: 20.0, max_torque_nm: 1.0e5}
wheel_modules:
  steering_rate_limit_rad_per_s: 5.0
  wheel_speed_limit_m_per_s: 2.0
  steering_gain_per_s: 30.0
  steering_hysteresis_rad: 0.2

# Simulated time-of-flight sensing: world objects whose bounding sphere is within this distance
# of the base origin are published on rwbc/plant/obstacles.
tof_range_m: 2.0

realtime:
  # A command answering a step older than this (in plant time) no longer drives the robot: brake.
  command_max_age_s: 0.02
lockstep:
  timeout_ms: 100        # no command for the published step within this → brake, step, go on
  # Poll (yielding) this long for the command before blocking: saves the plant thread's wake-up
  # on each step, and on the loaded 2-core machines the wake-ups that came milliseconds late
  # (bench_plant_dds: real-time factor 2.7-3.8 with, 1.9-2.6 without, interleaved runs).
  # Costs CPU while waiting; 0 = block at once.
  spin_us: 300

publish:                 # decimation of the non-sensor topics (every N plant steps)
  obstacles_every_steps: 100
  ground_truth_every_steps: 10
  contacts_every_steps: 10
ground_truth_links: [right_tcp, left_tcp, torso_frame, head_link]

log:
  invalid_command_period_s: 1.0   # at most one "command rejected" warning per period
