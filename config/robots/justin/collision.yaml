# Self-collision model of justin.urdf: the paper's 28 sphere-swept convex hulls (left arm 8,
# right arm 8, base 5, torso 4, head 2, floor 1); read by rwbc::config::LoadCollisionModel.
#
# A hull is a convex core swept by a sphere of `radius` (m), in the coordinates of URDF link `link`:
#   shape: point    point: [x, y, z]                  (a sphere)
#   shape: segment  points: [[x, y, z], [x, y, z]]    (a capsule)
#   shape: points   points: [[x, y, z], ...]          (the convex hull of >= 1 points)
# Arm hulls were placed from the zero pose of generate_justin_urdf.py: shoulder, elbow and wrist
# spheres/capsules lie on the joint axes (LWR links 3 and 5 rotate about the upper/fore-arm axis).
# upper_arm_1 starts 0.08 m out of the shoulder, which the shoulder sphere covers: a capsule from
# the shoulder point would keep a constant, always-active distance to the head.
# The fingers are covered by one envelope on the palm (their extended workspace), not per phalanx.
# The floor is a 20 m x 20 m rectangle at z = 0 with no thickness, on `world`.

activation_distance: 0.15  # m, d0 of control law §5

hulls:
  # --- left arm (8)
  - {name: left_shoulder, link: left_arm_link_1, shape: point, point: [0, 0, 0], radius: 0.08}
  - {name: left_upper_arm_1, link: left_arm_link_2, shape: segment, points: [[0, -0.08, 0], [0, -0.2, 0]], radius: 0.07}
  - {name: left_upper_arm_2, link: left_arm_link_3, shape: segment, points: [[0, 0, 0.2], [0, 0, 0]], radius: 0.07}
  - {name: left_forearm_1, link: left_arm_link_4, shape: segment, points: [[0, 0, 0], [0, -0.195, 0]], radius: 0.065}
  - {name: left_forearm_2, link: left_arm_link_5, shape: segment, points: [[0, 0, 0.195], [0, 0, 0]], radius: 0.06}
  - {name: left_wrist, link: left_arm_link_6, shape: point, point: [0, 0, 0], radius: 0.06}
  - name: left_palm
    link: left_hand_link
    shape: points
    radius: 0.01
    points:
      - [-0.04, -0.035, 0.01]
      - [-0.04, -0.035, 0.07]
      - [-0.04, 0.035, 0.01]
      - [-0.04, 0.035, 0.07]
      - [0.04, -0.035, 0.01]
      - [0.04, -0.035, 0.07]
      - [0.04, 0.035, 0.01]
      - [0.04, 0.035, 0.07]
  # envelope of the extended fingers (on the palm)
  - name: left_fingers
    link: left_hand_link
    shape: points
    radius: 0.02
    points:
      - [-0.035, -0.02, 0.08]
      - [-0.035, -0.02, 0.17]
      - [-0.035, 0.02, 0.08]
      - [-0.035, 0.02, 0.17]
      - [0.035, -0.02, 0.08]
      - [0.035, -0.02, 0.17]
      - [0.035, 0.02, 0.08]
      - [0.035, 0.02, 0.17]
  # --- right arm (8)
  - {name: right_shoulder, link: right_arm_link_1, shape: point, point: [0, 0, 0], radius: 0.08}
  - {name: right_upper_arm_1, link: right_arm_link_2, shape: segment, points: [[0, 0.08, 0], [0, 0.2, 0]], radius: 0.07}
  - {name: right_upper_arm_2, link: right_arm_link_3, shape: segment, points: [[0, 0, -0.2], [0, 0, 0]], radius: 0.07}
  - {name: right_forearm_1, link: right_arm_link_4, shape: segment, points: [[0, 0, 0], [0, 0.195, 0]], radius: 0.065}
  - {name: right_forearm_2, link: right_arm_link_5, shape: segment, points: [[0, 0, -0.195], [0, 0, 0]], radius: 0.06}
  - {name: right_wrist, link: right_arm_link_6, shape: point, point: [0, 0, 0], radius: 0.06}
  - name: right_palm
    link: right_hand_link
    shape: points
    radius: 0.01
    points:
      - [-0.04, -0.035, 0.01]
      - [-0.04, -0.035, 0.07]
      - [-0.04, 0.035, 0.01]
      - [-0.04, 0.035, 0.07]
      - [0.04, -0.035, 0.01]
      - [0.04, -0.035, 0.07]
      - [0.04, 0.035, 0.01]
      - [0.04, 0.035, 0.07]
  # envelope of the extended fingers (on the palm)
  - name: right_fingers
    link: right_hand_link
    shape: points
    radius: 0.02
    points:
      - [-0.035, -0.02, 0.08]
      - [-0.035, -0.02, 0.17]
      - [-0.035, 0.02, 0.08]
      - [-0.035, 0.02, 0.17]
      - [0.035, -0.02, 0.08]
      - [0.035, -0.02, 0.17]
      - [0.035, 0.02, 0.08]
      - [0.035, 0.02, 0.17]
  # --- base (5)
  - name: base_platform
    link: base_link
    shape: points
    radius: 0.05
    points:
      - [-0.3, -0.21, 0.05]
      - [-0.3, -0.21, 0.15]
      - [-0.3, 0.21, 0.05]
      - [-0.3, 0.21, 0.15]
      - [0.3, -0.21, 0.05]
      - [0.3, -0.21, 0.15]
      - [0.3, 0.21, 0.05]
      - [0.3, 0.21, 0.15]
  - {name: base_wheel_fl, link: leg_fl_link, shape: point, point: [0, 0, -0.02], radius: 0.12}
  - {name: base_wheel_fr, link: leg_fr_link, shape: point, point: [0, 0, -0.02], radius: 0.12}
  - {name: base_wheel_rl, link: leg_rl_link, shape: point, point: [0, 0, -0.02], radius: 0.12}
  - {name: base_wheel_rr, link: leg_rr_link, shape: point, point: [0, 0, -0.02], radius: 0.12}
  # --- torso (4)
  # column from above the plate to the hip (rotation-invariant about joint 1)
  - {name: torso_column, link: torso_link_1, shape: segment, points: [[0, 0, -0.5], [0, 0, 0]], radius: 0.12}
  - {name: torso_lower, link: torso_link_2, shape: segment, points: [[0, 0, 0], [0.3, 0, 0]], radius: 0.1}
  - {name: torso_upper, link: torso_link_3, shape: segment, points: [[0, 0, 0], [0.3, 0, 0]], radius: 0.09}
  - name: torso_chest
    link: torso_link_4
    shape: points
    radius: 0.03
    points:
      - [0, -0.06, -0.16]
      - [0, -0.06, 0.16]
      - [0, 0.12, -0.16]
      - [0, 0.12, 0.16]
      - [0.22, -0.06, -0.16]
      - [0.22, -0.06, 0.16]
      - [0.22, 0.12, -0.16]
      - [0.22, 0.12, 0.16]
  # --- head (2)
  - {name: head_neck, link: neck_link_1, shape: segment, points: [[0, 0, -0.05], [0, 0, 0]], radius: 0.05}
  - name: head
    link: head_link
    shape: points
    radius: 0.03
    points:
      - [-0.04, -0.18, -0.06]
      - [-0.04, -0.18, 0.06]
      - [-0.04, -0.02, -0.06]
      - [-0.04, -0.02, 0.06]
      - [0.1, -0.18, -0.06]
      - [0.1, -0.18, 0.06]
      - [0.1, -0.02, -0.06]
      - [0.1, -0.02, 0.06]
  # --- floor (1)
  # a 20 m x 20 m rectangle at z = 0 with no thickness
  - name: floor
    link: world
    shape: points
    radius: 0.0
    points:
      - [-10, -10, 0]
      - [10, -10, 0]
      - [10, 10, 0]
      - [-10, 10, 0]

# Pairs never checked. Each entry names a hull or a link (= every hull on that link). Pairs of hulls
# on the same rigid body of the model (fixed links merged, locked joints) are excluded automatically.
# Reasons: (adj) adjacent or overlapping at the joint by construction; (const) relative motion cannot
# change the distance, or joint limits keep them apart; (floor) wheels stand on the floor.
excluded_pairs:
  # base and floor (floor)
  - [floor, base_link]
  - [floor, leg_fl_link]
  - [floor, leg_fr_link]
  - [floor, leg_rl_link]
  - [floor, leg_rr_link]
  # the torso column turns about the vertical only: its height above the floor never changes
  - [floor, torso_link_1]
  # wheel modules (adj / const)
  - [base_link, leg_fl_link]
  - [base_link, leg_fr_link]
  - [base_link, leg_rl_link]
  - [base_link, leg_rr_link]
  - [leg_fl_link, leg_fr_link]
  - [leg_fl_link, leg_rl_link]
  - [leg_fl_link, leg_rr_link]
  - [leg_fr_link, leg_rl_link]
  - [leg_fr_link, leg_rr_link]
  - [leg_rl_link, leg_rr_link]
  # torso chain (adj; q2, q3 limits and the chest coupling keep 1-3 and 2-4 apart)
  - [base_link, torso_link_1]
  - [torso_link_1, torso_link_2]
  - [torso_link_1, torso_link_3]
  - [torso_link_2, torso_link_3]
  - [torso_link_2, torso_link_4]
  - [torso_link_3, torso_link_4]
  # head (adj; the shoulder spheres are fixed to the chest and the head only pans and tilts)
  - [torso_link_4, neck_link_1]
  - [torso_link_4, head_link]
  - [neck_link_1, head_link]
  - [neck_link_1, left_arm_link_1]
  - [neck_link_1, right_arm_link_1]
  - [head_link, left_arm_link_1]
  - [head_link, right_arm_link_1]
  # the chest coupling (q3 = -q1 - q2) keeps the head above torso_link_3
  - [torso_link_3, neck_link_1]
  - [torso_link_3, head_link]
  # left arm chain (adj: neighbours and next-but-one links share a joint region)
  - [torso_link_4, left_arm_link_1]
  - [torso_link_4, left_arm_link_2]
  - [left_arm_link_1, left_arm_link_2]
  - [left_arm_link_1, left_arm_link_3]
  - [left_arm_link_2, left_arm_link_3]
  - [left_arm_link_2, left_arm_link_4]
  - [left_arm_link_3, left_arm_link_4]
  - [left_arm_link_3, left_arm_link_5]
  - [left_arm_link_4, left_arm_link_5]
  - [left_arm_link_4, left_arm_link_6]
  - [left_arm_link_5, left_arm_link_6]
  - [left_arm_link_5, left_hand_link]
  - [left_arm_link_6, left_hand_link]
  - [left_arm_link_4, left_hand_link]  # (const) joint 6 bends <= 80 deg: the hand cannot fold back
  # right arm chain (adj: neighbours and next-but-one links share a joint region)
  - [torso_link_4, right_arm_link_1]
  - [torso_link_4, right_arm_link_2]
  - [right_arm_link_1, right_arm_link_2]
  - [right_arm_link_1, right_arm_link_3]
  - [right_arm_link_2, right_arm_link_3]
  - [right_arm_link_2, right_arm_link_4]
  - [right_arm_link_3, right_arm_link_4]
  - [right_arm_link_3, right_arm_link_5]
  - [right_arm_link_4, right_arm_link_5]
  - [right_arm_link_4, right_arm_link_6]
  - [right_arm_link_5, right_arm_link_6]
  - [right_arm_link_5, right_hand_link]
  - [right_arm_link_6, right_hand_link]
  - [right_arm_link_4, right_hand_link]  # (const) joint 6 bends <= 80 deg: the hand cannot fold back

# Hulls repelled from external obstacles (control law §6): the base hulls always, the arm hulls
# while the controller parameter obstacles.arms > 0.5, the torso hulls while obstacles.torso > 0.5
# (a base driven up to a table brings the torso, which leans out over the platform's edge, into
# it; the paper's Fig. 18 leans the torso over the table with base and arm avoidance only).
obstacle_hulls:
  base: [base_platform, base_wheel_fl, base_wheel_fr, base_wheel_rl, base_wheel_rr]
  torso: [torso_column, torso_lower, torso_upper, torso_chest]
  arms: [left_upper_arm_1, left_upper_arm_2, left_forearm_1, left_forearm_2, left_wrist, left_palm,
         left_fingers, right_upper_arm_1, right_upper_arm_2, right_forearm_1, right_forearm_2,
         right_wrist, right_palm, right_fingers]
