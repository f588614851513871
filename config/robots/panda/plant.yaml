# rwbc-plant --robot config/robots/panda: the arm on the floor in Franka's ready pose, the
# gripper half open.
robot_name: panda
time_step_s: 0.001
solver: {type: worldstep, iterations: 50, erp: 0.2, cfm: 1.0e-10}
gravity_m_per_s2: [0.0, 0.0, -9.81]
seed: 1
floor: true
contacts: {mu: 0.8, max_per_pair: 4, self_collision: true}
initial_positions:
  panda_joint2: -0.785
  panda_joint4: -2.356
  panda_joint6: 1.571
  panda_joint7: 0.785
  panda_finger_joint1: 0.02
brake: {torque_fraction: 1.0}
