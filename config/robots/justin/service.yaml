# rwbc-service configuration for the Justin-like robot (service/src/config.cpp; every key except the
# four paths is optional, defaults in rwbc::service::ServiceConfig; unknown keys are errors).
# Paths are relative to this file. --domain and --namespace on the command line override.

urdf: justin.urdf
model: model.yaml
collision: collision.yaml
controller: controller.yaml

robot_namespace: ""        # topic prefix: "<ns>/rwbc/..." (two robots on one domain)
domain: 0

rates:                     # decimated from the control rate (one step per plant sample)
  state_hz: 100            # rwbc/state
  diagnostics_hz: 10       # rwbc/diagnostics
  status_hz: 2             # rwbc/status, besides every mode change

watchdog:
  timeout_ms: 30           # no sensor sample for this long -> FAULT (stop commanding)
  resume_on_recovery: false  # false: re-latch and wait for ACTIVATE when sensors return

control_thread:
  # SCHED_FIFO priority of the thread that runs one control step per sensor sample (1..99; 0: the
  # default scheduler). It needs CAP_SYS_NICE or an RLIMIT_RTPRIO that high; without either the
  # service logs a warning and runs at the default scheduler.
  priority: 50

ramps:
  mode_s: 0.5              # Cartesian/posture stiffness into / out of GRAVITY_COMPENSATION
  task_s: 0.2              # task weight on ENABLE_TASK / DISABLE_TASK
  max_gain_s: 30.0         # longest GainUpdate.ramp_time_s accepted

goals:
  max_distance_m: 2.5      # a TCP or torso target farther than this from reach_frame is rejected
  max_base_distance_m: 10.0  # a base pose target farther than this from the base now is rejected
  reach_frame: base_link
  min_duration_s: 0.05     # cubic / quintic goals
  max_duration_s: 60.0
  position_tolerance_m: 0.01       # SUCCEEDED: trajectory ended and error below these
  orientation_tolerance_rad: 0.05
  joint_tolerance_rad: 0.05
  settle_timeout_s: 3.0            # ABORTED if not within tolerance this long after the end
  base_correction_s: 0.5           # base goals: the base's remaining error driven out over this

gaze:                      # PostureGoal.gaze_point_m: the head's ray aimed by pan and tilt
  joints: [neck_joint_1, neck_joint_2]   # pan, tilt (position controlled: neck admittance q_r)
  frame: head_link         # on the tilt joint's body; x looks forward in the zero pose
  eye_m: [0.1, -0.1, 0.0]  # ray origin in that frame (-y is up), m
  direction: [1.0, 0.0, 0.0]
  tolerance_rad: 0.05      # SUCCEEDED when the measured ray is within this of the gaze point

obstacles:
  use_plant_sensing: true  # merge rwbc/plant/obstacles (simulated ToF) with rwbc/obstacles

hierarchy:                 # controller structure, fixed at start (control law §3, §4, §10, §11)
  projector: dynamically_consistent  # level-2 null space: dynamically_consistent | static | none
  # The paper's Sec. IV but for two measured exceptions: torso, base pose, posture and ICR in the
  # TCPs' null space, the torso frame relative to the base; the end stops and each arm's grad m
  # row above the TCPs. End stops in the TCPs' null space (the paper's): Fig. 16 through the
  # service ends in a limit cycle (base 0.71..0.88 m, right arm singular). Manipulability as the
  # paper's level-2 potential: a TCP sent into the table drives the arm's hulls 2.1 cm into the
  # body, a base goal into the table 7.1 cm (tests/integration/service/test_safety.cpp), and far
  # goals stretch an arm to m/m0 = 0.25. docs/control-law.md section 3.
  limits_above_tcp: true             # end stops above the TCP impedances (continuous projector)
  manipulability_constraint: true    # each arm's grad m a unilateral row of that projector
  torso_on_upper_body: true          # torso frame relative to the base (paper); false: world pose
  # The joint posture spring (not among the paper's tasks) on every joint from ACTIVATE. false, the
  # paper's free null space: only on the fingers, on joints a posture goal named and on the arm of
  # a TCP switched off; Fig. 16 then keeps its new configuration, but its tracking error grows
  # from 0.13 to 0.31 m, Fig. 14 misses its settling bound and the joints drift at rest
  # (docs/control-law.md section 11).
  hold_posture: true
  # false (with controller.yaml's posture.joint_damping_fraction 0): the paper's law, -N D qdot.
  # The passive option: true, with posture.joint_damping_fraction 0.2 (passive joint damping):
  # torso/posture damp the null-space velocity N^T qdot (-N D N^T qdot, dissipative for any N);
  # energy rise on the ODE plant 19 uJ over 10 s (1.9e-6 E0) instead of 1.3e-4 E0; Fig. 14,
  # 16, 17, far goals, Fig. 18 pass. Not the default: with the left TCP, torso and base held in
  # the world while the right TCP goes 1 m forward the base cycles at the far point.
  nullspace_velocity_damping: false
  # true: the power the projections inject (excess power > 0) is paid from an energy tank that
  # a share of the dissipation fills (controller.yaml energy_tank.*); the law is the paper's
  # while the tank can pay and yields towards the unprojected torque when it cannot, so kinetic
  # + potential + tank energy never increases with fixed goals. Suspended while a TCP or torso
  # trajectory runs. Not with nullspace_velocity_damping.
  energy_tank: false
