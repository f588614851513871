# The arms' hulls, from the URDF's collision cylinders (sphere-swept segments along each link's z,
# radius 0.06 m) and a point on each gripper. Only the two arms avoid each other: the pairs within
# one arm are excluded (neighbours overlap at their joints), and there are no torso or head hulls.
activation_distance: 0.15  # m, d0 of control law §5

hulls:
  - {name: right_upper_elbow, link: right_upper_elbow_visual, shape: segment, points: [[0, 0, 0], [0, 0, 0.273]], radius: 0.06}
  - {name: right_upper_forearm, link: right_upper_forearm_visual, shape: segment, points: [[0, 0, 0], [0, 0, 0.272]], radius: 0.06}
  - {name: right_wrist, link: right_wrist, shape: segment, points: [[0, 0, -0.0825], [0, 0, 0.0825]], radius: 0.06}
  - {name: right_hand, link: right_hand_link, shape: point, point: [0, 0, 0], radius: 0.05}
  - {name: right_gripper, link: right_gripper, shape: point, point: [0, 0, 0], radius: 0.04}
  - {name: left_upper_elbow, link: left_upper_elbow_visual, shape: segment, points: [[0, 0, 0], [0, 0, 0.273]], radius: 0.06}
  - {name: left_upper_forearm, link: left_upper_forearm_visual, shape: segment, points: [[0, 0, 0], [0, 0, 0.272]], radius: 0.06}
  - {name: left_wrist, link: left_wrist, shape: segment, points: [[0, 0, -0.0825], [0, 0, 0.0825]], radius: 0.06}
  - {name: left_hand, link: left_hand_link, shape: point, point: [0, 0, 0], radius: 0.05}
  - {name: left_gripper, link: left_gripper, shape: point, point: [0, 0, 0], radius: 0.04}

excluded_pairs:
  - [right_upper_elbow_visual, right_upper_forearm_visual]
  - [right_upper_elbow_visual, right_wrist]
  - [right_upper_elbow_visual, right_hand_link]
  - [right_upper_elbow_visual, right_gripper]
  - [right_upper_forearm_visual, right_wrist]
  - [right_upper_forearm_visual, right_hand_link]
  - [right_upper_forearm_visual, right_gripper]
  - [right_wrist, right_hand_link]
  - [right_wrist, right_gripper]
  - [right_hand_link, right_gripper]
  - [left_upper_elbow_visual, left_upper_forearm_visual]
  - [left_upper_elbow_visual, left_wrist]
  - [left_upper_elbow_visual, left_hand_link]
  - [left_upper_elbow_visual, left_gripper]
  - [left_upper_forearm_visual, left_wrist]
  - [left_upper_forearm_visual, left_hand_link]
  - [left_upper_forearm_visual, left_gripper]
  - [left_wrist, left_hand_link]
  - [left_wrist, left_gripper]
  - [left_hand_link, left_gripper]

obstacle_hulls:
  arms: [right_upper_elbow, right_upper_forearm, right_wrist, right_hand, right_gripper,
         left_upper_elbow, left_upper_forearm, left_wrist, left_hand, left_gripper]
