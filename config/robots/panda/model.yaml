# Franka Emika Panda (example-robot-data's URDF with sphere and cylinder collision geometry, from
# RWBC_SHARED_DIR): a fixed base, one 7-joint arm and a two-finger gripper whose second finger
# mimics the first (the controller couples it; so does the plant). Read by the controller and the
# plant (service/config).

# The one TCP, between the fingertips; the arm from base to flange.
tcp_frames: {right: panda_hand_tcp}
arm_joints:
  right: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,
          panda_joint7]
# The gripper's finger: its own, soft posture stiffness (posture.hand_stiffness).
hand_joint_prefixes: [panda_finger_]
