# The Justin-like robot's data for the paper's experiments run through the real processes
# (clients/scenarios/run_scenario.py --robot config/robots/justin, the default): the joint
# positions and link names each scenario needs. Read by clients/scenarios/rwbc_scenarios/robot.py
# only (not by the service nor the plant). The scenarios' method (durations, forces, gains, the
# table of Fig. 18) stays in clients/scenarios/rwbc_scenarios/scenarios.py; what model.yaml says
# is read from there: the TCP frames (the pushes of fig17 are on tcp_frames.right), the torso
# frame (fig18's torso goal) and the wheel modules (base_wheels: names, nominal positions, and
# through the URDF the leg, steering and wheel links of fig11-13 and the wheel-floor contacts of
# fig7 and fig18). reach-and-return, fig14 and fig16 need nothing here.
# A scenario whose keys are missing stops before it starts, naming this file and the key.

# fig7: self-collision avoidance (tests/closed_loop/collision/test_fig7_collision.cpp). In
# gravity compensation the left forearm is pushed onto the right one, once per damping ratio.
fig7:
  # The start pose (plant.yaml initial_positions; also the posture goal back to it between the
  # throws), rad: the arms crossed in front of the body, forearm hulls 0.28 m apart, every other
  # pair > 0.12 m; joints not listed (torso, neck) at 0.
  start_pose:
    right_arm_joint_1: 0.319
    right_arm_joint_2: 0.518
    right_arm_joint_3: 1.189
    right_arm_joint_4: 1.505
    right_arm_joint_5: 0.939
    right_arm_joint_6: -0.217
    right_arm_joint_7: 0.656
    left_arm_joint_1: -0.259
    left_arm_joint_2: -0.405
    left_arm_joint_3: -0.785
    left_arm_joint_4: 1.718
    left_arm_joint_5: -0.975
    left_arm_joint_6: 0.680
    left_arm_joint_7: -0.617
  # The link pushed (rwbc-push --link): the left forearm.
  push_link: left_arm_link_4
  # The link pushed towards: the right forearm. The push's direction is from point_m of
  # push_link to point_m of target_link (world, from the plant's ground truth of both links).
  target_link: right_arm_link_4
  # The point pushed (rwbc-push --point), m in push_link's frame: along the forearm, near the
  # wrist (as the test).
  point_m: [0.0, -0.15, 0.0]
  # The arm pairs whose distance the fig7 figure draws: a hull whose collision.yaml name starts
  # with the first prefix against one with the second (rwbc/diagnostics active_collision_pairs).
  pair_hull_prefixes: [left_, right_]

# fig18: the right TCP reaches over a table while the base approaches it
# (tests/closed_loop/collision/test_fig18_table_reach.cpp).
fig18:
  # The start pose (plant.yaml initial_positions), rad: the test's arms in front of the body
  # (kArmsInFront of tests/closed_loop/justin_fixture.hpp) with right_arm_joint_7 at 1.0 rad, out
  # of its lower end-stop band; torso_joint_1 and the neck at 0 (not listed), torso_joint_4
  # following model.yaml's coupling.
  start_pose:
    torso_joint_2: 0.2
    torso_joint_3: 0.6
    torso_joint_4: -0.8
    right_arm_joint_1: 0.3
    right_arm_joint_2: 0.6
    right_arm_joint_3: 0.2
    right_arm_joint_4: 1.3
    right_arm_joint_5: 0.3
    right_arm_joint_6: 0.4
    right_arm_joint_7: 1.0
    left_arm_joint_1: -0.3
    left_arm_joint_2: 0.6
    left_arm_joint_3: -0.2
    left_arm_joint_4: 1.3
    left_arm_joint_5: 0.3
    left_arm_joint_6: 0.4
    left_arm_joint_7: 0.3
  # Hulls of collision.yaml's obstacle_hulls that are not repelled by obstacles in this scenario
  # (the service reads an edited copy of collision.yaml): the grasping hand's palm and fingers,
  # which must reach the object above the table.
  hulls_not_repelled: [right_palm, right_fingers]
