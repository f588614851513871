# rwbc-plant --robot config/robots/baxter: the arms bent in front of the body. The URDF's root
# (base) is fixed in the world at z = 0 with the pedestal below it, so there is no floor (the
# grippers work near z = 0).
robot_name: baxter
time_step_s: 0.001
solver: {type: worldstep, iterations: 50, erp: 0.2, cfm: 1.0e-10}
gravity_m_per_s2: [0.0, 0.0, -9.81]
seed: 1
floor: false
contacts: {mu: 0.8, max_per_pair: 4, self_collision: true}
initial_positions:
  right_s1: -0.55
  right_e1: 1.5
  right_w1: 0.3
  left_s1: -0.55
  left_e1: 1.5
  left_w1: 0.3
brake: {torque_fraction: 1.0}
