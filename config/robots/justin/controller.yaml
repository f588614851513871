# Controller parameters of the Justin-like robot: every gain and threshold of rwbc::core's
# ParameterSet (service/core/include/rwbc/core/common/params.hpp), with the same dotted names
# (section.subsection.name), units and ranges. The defaults in code equal the values here;
# tests/unit/controller checks that this file lists exactly those names and values.
# Parsed outside the core (rwbc-service); live updates go through the same validation.

cartesian:
  right:
    stiffness_translational: 500.0  # N/m, [0.0, 5000.0]: right TCP translational stiffness (isotropic, desired frame)
    stiffness_rotational: 100.0  # Nm/rad, [0.0, 500.0]: right TCP rotational stiffness (quaternion spring)
    damping_ratio: 0.7  # 1, [0.0, 2.0]: right TCP damping ratio (double diagonalisation)
    max_force: 250.0  # N, [1.0, 2000.0]: right TCP spring force saturation (goals far away)
    weight: 1.0  # 1, [0.0, 1.0]: right TCP impedance on (1) / off (0), ramped
  left:
    stiffness_translational: 500.0  # N/m, [0.0, 5000.0]: left TCP translational stiffness (isotropic, desired frame)
    stiffness_rotational: 100.0  # Nm/rad, [0.0, 500.0]: left TCP rotational stiffness (quaternion spring)
    damping_ratio: 0.7  # 1, [0.0, 2.0]: left TCP damping ratio (double diagonalisation)
    max_force: 250.0  # N, [1.0, 2000.0]: left TCP spring force saturation (goals far away)
    weight: 1.0  # 1, [0.0, 1.0]: left TCP impedance on (1) / off (0), ramped
  inverse_inertia_regularisation: 0.0001  # 1/kg, [0.0, 1.0]: eps^2 added to J M^-1 J^T before inverting (singularities)

torso:
  stiffness_translational: 100.0  # N/m, [0.0, 5000.0]: torso frame translational stiffness (level 2)
  stiffness_rotational: 30.0  # Nm/rad, [0.0, 500.0]: torso frame rotational stiffness (level 2)
  damping_ratio: 0.7  # 1, [0.0, 2.0]: torso frame damping ratio
  max_force: 100.0  # N, [1.0, 2000.0]: torso frame spring force saturation (goals far away)
  weight: 1.0  # 1, [0.0, 1.0]: torso impedance on / off, ramped

base_pose:
  stiffness_translational: 20.0  # N/m, [0.0, 5000.0]: base pose translational stiffness (level 2)
  stiffness_rotational: 10.0  # Nm/rad, [0.0, 1000.0]: base pose rotational stiffness (level 2)
  damping_ratio: 0.7  # 1, [0.0, 2.0]: base pose damping ratio
  max_force: 100.0  # N, [1.0, 2000.0]: base pose spring force saturation (goals far away)
  weight: 1.0  # 1, [0.0, 1.0]: base pose impedance on / off

posture:
  stiffness: 10.0  # Nm/rad, [0.0, 1000.0]: joint posture stiffness (torso, arms)
  # hand_stiffness: 0.1 rather than 1.0. The finger chains are light (~5e-5 kg m^2 a
  # joint) and in real time every command reaches the plant at least one step late. With the
  # command d steps late the hold on the ODE plant is lost above about 1.0 (d = 1), 0.3..0.5
  # (d = 2), 0.1..0.3 (d = 3) Nm/rad: the fingers swing at hundreds of rad/s and take the arms with
  # them. 0.1 holds up to d = 4 (tests/closed_loop/controller/test_command_delay.cpp).
  hand_stiffness: 0.1  # Nm/rad, [0.0, 100.0]: joint posture stiffness of the finger joints
  damping_ratio: 0.7  # 1, [0.0, 2.0]: joint posture damping
  weight: 1.0  # 1, [0.0, 1.0]: joint posture on / off
  # gamma: -gamma D q_dot of the posture damping D also acts unprojected (passive). 0 = the
  # paper's law. For the passive option (service.yaml hierarchy.nullspace_velocity_damping true)
  # set 0.2: with the damping on N^T q_dot alone no level-2 damping reaches the task-driven
  # motion and the Fig. 14 step misses (16 mm after 0.5 s); with 0.2 it settles (7.1 mm).
  joint_damping_fraction: 0.0  # 1, [0.0, 1.0]: share of the posture damping also applied unprojected, as joint damping

com:
  stiffness: 200.0  # N/m, [0.0, 5000.0]: centre-of-mass stiffness, horizontal, base frame (level 2)
  damping_ratio: 0.7  # 1, [0.0, 2.0]: centre-of-mass damping ratio
  max_force: 50.0  # N, [1.0, 500.0]: centre-of-mass spring force saturation
  weight: 0.0  # 1, [0.0, 1.0]: centre-of-mass impedance on / off

joint_limits:
  activation_band: 0.17453292519943  # rad, [0.01, 0.8]: end-stop band q_a inside each limit
  max_torque: 30.0  # Nm, [0.0, 300.0]: end-stop torque at the limit (tau_max)
  damping_ratio: 0.7  # 1, [0.0, 2.0]: end-stop damping ratio
  activation_time: 0.2  # s, [0.01, 2.0]: continuous projector: activation rate limit, |da/dt| <= 1/T
  weight: 1.0  # 1, [0.0, 1.0]: end stops on / off

manipulability:
  # m0 = 15 % quantile of the right arm's manipulability over 4000 uniform samples inside the
  # torso and arm limits (tests/unit/controller/test_passivity.cpp, ThresholdIsTheFifteenPercentQuantile:
  # 0.001205; median 0.0039).
  threshold: 0.0012  # m^6, [1e-9, 10.0]: threshold m0 of sqrt(det(J J^T)) (scaled arm Jacobian): the arm stays above it
  # k_m = 150 (was 50, before that 10): the potential must keep a stretched arm out of the grad m
  # row's band. At 50 Fig. 16 as the service runs it (1 m forward, 6 s) cycled at the far point,
  # the base swinging 0.58..0.92 m with the row at activation 0.4..0.59; at 150 it settled
  # (tests/closed_loop/controller/test_fig16_service.cpp). These figures are from before the
  # onset factor, with the potential and the row starting at m0 itself.
  gain: 150.0  # Nm, [0.0, 200.0]: manipulability potential gain k_m
  length_scale: 0.4  # m, [0.01, 5.0]: length that scales the angular rows of the arm Jacobian
  damping_ratio: 0.7  # 1, [0.0, 2.0]: manipulability damping ratio
  weight: 1.0  # 1, [0.0, 1.0]: manipulability avoidance on / off
  # Below m_on = onset_factor * m0 the potential acts and each arm's row grad m enters the
  # continuous null-space projector above the TCP impedances (control law §4, §10) with
  # a = smoothstep((m_on - d)/(m_on - m0)), d = m + anticipation_time * min(0, dm/dt), fully
  # active at m0; while it is active a one-sided damper decelerates a falling m at a * brake_rate
  # (ManipulabilityTask in service/core/include/rwbc/core/tasks/tasks.hpp). The closed-loop far-goal
  # tests (five step goals 1.2-2 m away) assert m >= m0 on both arms; the lowest was 1.05 m0.
  # Before (potential and row from m0, the row full at 0.4 m0, no anticipation or damper,
  # activation_time 0.05 s) those arms fell to 0.54 m0.
  # Tried: onset 2 m0 alone kept 1.15 m0 but trapped Fig. 18's reach over the table in the band
  # (0.11 m short); 1.25 and 1.5 m0 with anticipation 0.05 s trapped it too (0.13-0.17 m).
  # 1.2 m0 with anticipation 0.1 s reaches Fig. 18 as before and costs Fig. 16 0.146 -> 0.151 m
  # of tracking error.
  onset_factor: 1.2  # 1, [1.05, 10.0]: potential and grad m row start at m_on = factor * m0; the row is fully active at m0
  # activation_time 0.01 s is shorter than control law §4's 0.1-0.3 s: at 0.05 s the row was only
  # at 0.6 when a flung arm's m turned.
  activation_time: 0.01  # s, [0.005, 2.0]: continuous projector: activation rate limit of the grad m rows, |da/dt| <= 1/T
  anticipation_time: 0.1  # s, [0.0, 1.0]: the grad m row's activation is taken at m + T min(0, dm/dt)
  brake_rate: 50.0  # 1/s, [0.0, 1000.0]: while the row is active, one-sided damping decelerates a falling m at this rate

nullspace_damping:
  gain: 2.0  # Nms/rad, [0.0, 200.0]: null-space damping D_n (upper body)

hierarchy:
  regularisation: 1e-08  # 1/kg, [0.0, 1.0]: eps^2 added to J M^-1 J^T (or J J^T) in the null-space projector

# Used only with service.yaml hierarchy.energy_tank true: what the projections inject (the
# excess power Pi > 0) is paid from a tank that a share of the dissipation (Pi < 0) fills.
energy_tank:
  fill_fraction: 0.1  # 1, [0.0, 1.0]: share of the dissipated power -Pi stored in the energy tank (hierarchy.energy_tank)
  max_energy: 2.0  # J, [0.0, 1000.0]: energy tank capacity: what it holds beyond is dissipated
  initial_energy: 0.5  # J, [0.0, 1000.0]: energy in the tank at activation

base:
  mass_translational: 60.0  # kg, [1.0, 2000.0]: base admittance virtual mass M_b (x, y)
  inertia_rotational: 15.0  # kg m^2, [0.1, 1000.0]: base admittance virtual inertia (theta)
  damping_translational: 300.0  # Ns/m, [1.0, 10000.0]: base admittance damping D_b (x, y)
  damping_rotational: 60.0  # Nms/rad, [0.1, 10000.0]: base admittance damping (theta)
  force_threshold: 10.0  # N, [0.0, 500.0]: virtual stiction F_s: no motion while |tau_b,xy| < F_s
  moment_threshold: 3.0  # Nm, [0.0, 200.0]: virtual stiction M_s: no rotation while |tau_b,theta| < M_s
  max_velocity_translational: 1.0  # m/s, [0.0, 2.0]: base velocity command limit (x, y)
  max_velocity_rotational: 1.0  # rad/s, [0.0, 3.0]: base velocity command limit (theta)

neck:
  inertia: 0.05  # kg m^2, [1e-3, 10.0]: neck admittance inertia M_n
  damping: 1.0  # Nms/rad, [1e-3, 100.0]: neck admittance damping D_n
  stiffness: 10.0  # Nm/rad, [0.0, 1000.0]: neck admittance stiffness K_n towards q_r

self_collision:
  max_force: 100.0  # N, [0.0, 1000.0]: self-collision repulsion F_max at contact (F = F_max (1 - d/d0)^2)
  barrier_force: 1500.0  # N, [0.0, 20000.0]: safety barrier F_b at contact (F_b (1 - d/d_b)^2 on top); >= 2 x the saturated springs
  barrier_distance: 0.05  # m, [0.005, 0.2]: safety barrier layer d_b
  activation_distance: 0.15  # m, [0.01, 0.5]: self-collision activation distance d0
  damping_ratio: 0.7  # 1, [0.0, 2.0]: self-collision damping ratio per pair
  weight: 1.0  # 1, [0.0, 1.0]: self-collision avoidance on / off, ramped

obstacles:
  max_force: 100.0  # N, [0.0, 1000.0]: obstacle repulsion F_max at contact
  barrier_force: 1500.0  # N, [0.0, 20000.0]: safety barrier F_b at contact (F_b (1 - d/d_b)^2 on top); >= 2 x the saturated springs
  barrier_distance: 0.05  # m, [0.005, 0.2]: safety barrier layer d_b
  activation_distance: 0.2  # m, [0.01, 1.0]: obstacle activation distance d0
  damping_ratio: 0.7  # 1, [0.0, 2.0]: obstacle repulsion damping ratio
  arms: 1.0  # 1, [0.0, 1.0]: also repel the arm hulls from obstacles (> 0.5), else the base hulls only
  torso: 1.0  # 1, [0.0, 1.0]: also repel the torso hulls from obstacles (> 0.5)
  weight: 1.0  # 1, [0.0, 1.0]: obstacle avoidance on / off, ramped

saturation:
  effort_fraction: 1.0  # 1, [0.05, 1.0]: torques are clipped at this fraction of the URDF effort limits

control:
  period: 0.001  # s, [1e-4, 0.02]: nominal control period (used when the state time does not advance)

icr:
  weight: 1.0  # 1, [0.0, 1.0]: ICR singularity avoidance on / off (control law §7)
  gain: 600.0  # Ns/m, [0.0, 20000.0]: kappa: f_ICR = -kappa |nu|_L^2 grad_nu W (workless)
  length_scale: 0.4  # m, [0.05, 5.0]: L of the ICR sphere h = (-v_y, v_x, L w)/|.|
  extent_fraction: 0.9  # 1, [0.0, 1.0]: field radius / half the angular gap to the nearest wheel (<= 1: no overlap)
  max_extent: 0.5  # rad, [0.01, 0.785]: cap on the ICR field radius on the sphere
  max_steering_rate: 4.0  # rad/s, [0.0, 50.0]: workless limiter: steering rate the ICR motion may demand (0 = off)

legs:
  weight: 1.0  # 1, [0.0, 1.0]: leg repulsion on (1) / legs held (0)
  gain: 150.0  # N, [0.0, 2000.0]: leg repulsion force at the ICR (along the leg)
  mass: 5.0  # kg, [0.1, 500.0]: leg admittance virtual mass
  damping: 300.0  # Ns/m, [1.0, 10000.0]: leg admittance damping
  stiffness: 1000.0  # N/m, [0.0, 100000.0]: leg admittance spring towards leg length 0
  max_velocity: 0.2  # m/s, [0.0, 1.0]: leg velocity command limit (URDF 0.2 m/s)
  tracking_gain: 10.0  # 1/s, [0.0, 100.0]: leg command correction towards the desired length
  limit_margin: 0.005  # m, [0.0, 0.05]: desired leg lengths stay this far inside the URDF limits
