# KUKA LBR iiwa 14 (Drake's URDF with sphere collision geometry, from RWBC_SHARED_DIR): a fixed
# base and one 7-joint arm. Read by the controller and the plant (service/config).

# The one TCP, at the flange's tool frame; the arm from base to flange.
tcp_frames: {right: iiwa_link_ee}
arm_joints:
  right: [iiwa_joint_1, iiwa_joint_2, iiwa_joint_3, iiwa_joint_4, iiwa_joint_5, iiwa_joint_6,
          iiwa_joint_7]
