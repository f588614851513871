# Kinematic facts about justin.urdf that URDF cannot express; read by the controller and the plant
# (service/config: rwbc::config::LoadModelOptions, LoadRobotDescriptionConfig).

# q_joint = offset + Σ multiplier * q_source. Torso: the 4th joint keeps the chest upright-ish,
# q3 = −q1 − q2 in control law §14's 0-based naming.
couplings:
  - joint: torso_joint_4
    offset: 0.0
    terms:
      - {source: torso_joint_2, multiplier: -1.0}
      - {source: torso_joint_3, multiplier: -1.0}

# The controller's model treats these as fixed at `position` (rad or m); the plant simulates them.
# The base is velocity-controlled through the virtual joints base_x/y/theta.
controller_locked_joints:
  - {joint: leg_fl_joint, position: 0.0}
  - {joint: leg_fr_joint, position: 0.0}
  - {joint: leg_rl_joint, position: 0.0}
  - {joint: leg_rr_joint, position: 0.0}
  - {joint: steer_fl_joint, position: 0.0}
  - {joint: steer_fr_joint, position: 0.0}
  - {joint: steer_rl_joint, position: 0.0}
  - {joint: steer_rr_joint, position: 0.0}
  - {joint: wheel_fl_joint, position: 0.0}
  - {joint: wheel_fr_joint, position: 0.0}
  - {joint: wheel_rl_joint, position: 0.0}
  - {joint: wheel_rr_joint, position: 0.0}

# Joints without torque control: torques on them go through an admittance to position commands.
position_controlled_joints: [neck_joint_1, neck_joint_2]

tcp_frames: {right: right_tcp, left: left_tcp}
torso_frame: torso_frame

# The controller's planar base: virtual joints x, y (prismatic, world) and theta (about z), driven
# by the base admittance. Omit for a fixed base.
base_joints: [base_x_joint, base_y_joint, base_theta_joint]

# Each arm, shoulder to wrist, named like its TCP (the manipulability task, control law §10).
arm_joints:
  right: [right_arm_joint_1, right_arm_joint_2, right_arm_joint_3, right_arm_joint_4,
          right_arm_joint_5, right_arm_joint_6, right_arm_joint_7]
  left: [left_arm_joint_1, left_arm_joint_2, left_arm_joint_3, left_arm_joint_4,
         left_arm_joint_5, left_arm_joint_6, left_arm_joint_7]

# Joints whose names start so are fingers: their own posture stiffness (posture.hand_stiffness).
hand_joint_prefixes: [right_hand_, left_hand_]

# Row limits beyond the URDF's, sum(coefficient q) in [lower, upper] (rad): the coupled
# torso_joint_4 = -q2 - q3 has the URDF range [-135 deg, 0], so q2 + q3 in [0, 135 deg].
linear_limits:
  - terms: [{joint: torso_joint_2, coefficient: 1.0}, {joint: torso_joint_3, coefficient: 1.0}]
    lower: 0.0
    upper: 2.356194490192345

# Steered-wheel base. nominal_xy: wheel contact point in base_link at q = 0 (m); the leg joint
# moves it along the horizontal radial direction (+ = outward). wheel_radius: rolling radius (m).
base_wheels:
  - {name: fl, leg_joint: leg_fl_joint, steer_joint: steer_fl_joint, wheel_joint: wheel_fl_joint, nominal_xy: [0.343, 0.257], wheel_radius: 0.08}
  - {name: fr, leg_joint: leg_fr_joint, steer_joint: steer_fr_joint, wheel_joint: wheel_fr_joint, nominal_xy: [0.343, -0.257], wheel_radius: 0.08}
  - {name: rl, leg_joint: leg_rl_joint, steer_joint: steer_rl_joint, wheel_joint: wheel_rl_joint, nominal_xy: [-0.343, 0.257], wheel_radius: 0.08}
  - {name: rr, leg_joint: leg_rr_joint, steer_joint: steer_rr_joint, wheel_joint: wheel_rr_joint, nominal_xy: [-0.343, -0.257], wheel_radius: 0.08}
