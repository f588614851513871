# rwbc-plant --robot config/robots/iiwa14: the arm on the floor, elbow bent.
robot_name: iiwa14
time_step_s: 0.001
solver: {type: worldstep, iterations: 50, erp: 0.2, cfm: 1.0e-10}
gravity_m_per_s2: [0.0, 0.0, -9.81]
seed: 1
floor: true
contacts: {mu: 0.8, max_per_pair: 4, self_collision: true}
initial_positions:
  iiwa_joint_2: 0.5
  iiwa_joint_4: -1.0
  iiwa_joint_6: 0.5
brake: {torque_fraction: 1.0}
