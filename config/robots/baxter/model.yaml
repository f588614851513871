# Rethink Baxter (example-robot-data's URDF, from RWBC_SHARED_DIR): a fixed base, two 7-joint
# arms with parallel grippers (each gripper's second finger mimics the first; the controller and
# the plant couple it) and a one-joint head. Read by the controller and the plant (service/config).

# The head pans behind a position interface, held where it is (no gaze: one joint cannot aim a
# camera at a point in 3-D).
position_controlled_joints: [head_pan]

# The TCPs at the grippers' tool frames; each arm from shoulder to wrist.
tcp_frames: {right: right_gripper, left: left_gripper}
arm_joints:
  right: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]
  left: [left_s0, left_s1, left_e0, left_e1, left_w0, left_w1, left_w2]
# The grippers' fingers: their own, soft posture stiffness (posture.hand_stiffness).
hand_joint_prefixes: [r_gripper_, l_gripper_]
