"""The scenario scripts: what each experiment sends to the service and the plant, and the
configuration it runs with. evaluate.py turns the recordings into the experiment's figures."""

import math
import threading

from .processes import ScenarioError

# label ("t = <s> s" after the scenario's t = 0), force (N, world), duration (s)
FIG17_PUSHES = (("t = 1 s", [0.0, 40.0, 0.0], 0.5), ("t = 5 s", [40.0, 0.0, -20.0], 0.5))

# The robot data of a scenario (start poses, the links it pushes and watches, the wheels) is the
# robot package's (run_scenario.py --robot): DIR/scenarios.yaml, and model.yaml and the URDF for
# what they already say (robot.py). What is here is the scenarios' method: durations, forces,
# gains and the world.

# Fig. 7 (tests/closed_loop/collision/test_fig7_collision.cpp): the arms crossed in front of the
# body (scenarios.yaml fig7.start_pose), the left forearm pushed onto the right one.
FIG7_ZETAS = (0.0, 0.7, 1.3)  # self_collision.damping_ratio, set live with rwbc-gains
FIG7_PUSH = {"force_n": 80.0, "duration_s": 0.1}  # at scenarios.yaml fig7.push_link/point_m
FIG7_OBSERVE_S = 1.2  # plant time after the push's start (the test runs 1.2 s)

# Figs. 11-13: one cubic base pose goal, linear in (x, y, theta) with one time law, so the
# commanded ICR keeps its distance R = D / dtheta from the platform centre and turns by -dtheta
# in the platform frame: from 60 deg to -60 deg it passes the wheels in that sweep (model.yaml
# base_wheels; the Justin-like robot's front wheels, at +-36.9 deg, 0.4286 m from the centre) at
# 5.7 cm, as the in-process test's ICR passes two wheels
# (tests/closed_loop/base/test_fig11_13_icr.cpp).
FIG11_ICR_PASS_M = 0.057  # R minus the distance of the farthest wheel in the sweep
FIG11_TURN = math.radians(120.0)
FIG11_DURATION_S = 3.0
FIG11_SETTLE_S = 1.0
FIG11_ICR_START = math.radians(60.0)
# The in-process test's base-tracking set-up: a stiff, unsaturated base pose spring, no stiction,
# light admittance damping, the barriers above the springs (core::Validate). The TCP and torso
# impedances are released: held in the world they would hold the base back.
FIG11_GAINS = ("cartesian.right.weight=0", "cartesian.left.weight=0", "torso.weight=0",
               "base_pose.stiffness_translational=3000", "base_pose.stiffness_rotational=1000",
               "base_pose.max_force=2000", "self_collision.barrier_force=6000",
               "obstacles.barrier_force=6000", "base.damping_translational=1",
               "base.damping_rotational=0.1", "base.force_threshold=0",
               "base.moment_threshold=0", "base.max_velocity_translational=2",
               "base.max_velocity_rotational=3", "icr.gain=1000", "legs.gain=1000")
# label, icr.weight, legs.weight (the test: off; on (field + rate limiter); on with the legs)
FIG11_RUNS = (("ICR off, legs held", 0, 0), ("ICR on, legs held", 1, 0),
              ("ICR on, legs on", 1, 1))

# Fig. 18 (tests/closed_loop/collision/test_fig18_table_reach.cpp) with the test's set-up as far
# as the processes allow: its table (front x = 0.65 m, 0.6 m deep, 1.4 m wide, top 0.72 m, no box)
# in the plant's world instead of plant.yaml's; its start posture (scenarios.yaml
# fig18.start_pose); the object 0.5 m behind the front edge and 0.15 m above the top, the hand
# turned +30 deg about world z, a 10 s cubic with 4 s to settle; base pose, torso frame and left
# TCP goals 0.4 m towards the table with the same law; base pose stiffness 100 N/m and obstacle
# activation distance 0.1 m and the torso not repelled (live gains); the grasping hand's hulls not repelled by obstacles
# (scenarios.yaml fig18.hulls_not_repelled, out of an edited collision.yaml).
FIG18_TABLE = {"front_x_m": 0.65, "depth_m": 0.6, "width_m": 1.4, "top_z_m": 0.72}
FIG18_OBJECT = {"behind_edge_m": 0.5, "above_top_m": 0.15, "yaw_rad": 0.5236}
FIG18_BASE_APPROACH_M = 0.4
FIG18_DURATION_S = 10.0
FIG18_SETTLE_S = 4.0
FIG18_GAINS = ("base_pose.stiffness_translational=100", "obstacles.activation_distance=0.1",
               "obstacles.torso=0")  # the paper's set-up: base and arms avoid the table


def fig18_collision(not_repelled, path):
    """An edit of the text of collision.yaml (at `path`): the hulls `not_repelled` out of
    obstacle_hulls."""
    def edit(text):
        out, in_obstacles, found = [], False, set()
        for line in text.splitlines():
            if line.startswith("obstacle_hulls:"):
                in_obstacles = True
            elif line and not line.startswith((" ", "#")):
                in_obstacles = False
            if in_obstacles:
                for name in not_repelled:
                    before = line
                    line = line.replace(f" {name},", "").replace(f", {name}]", "]")
                    if line != before:
                        found.add(name)
            out.append(line)
        missing = [n for n in not_repelled if n not in found]
        if missing:
            raise ScenarioError(f"{path}: obstacle_hulls lists no {', '.join(missing)} "
                                "(scenarios.yaml fig18.hulls_not_repelled)")
        return "\n".join(out) + "\n"
    return edit


def flow(values):
    """A YAML flow sequence or map of names / numbers, for a plant.yaml override."""
    if isinstance(values, dict):
        return "{" + ", ".join(f"{k}: {v}" for k, v in values.items()) + "}"
    return "[" + ", ".join(str(v) for v in values) + "]"


def wheel_contacts(robot):
    return {"wheel_links": robot.wheel_links()}


def setup_fig16(robot):
    # The target 1 m ahead of the right TCP (which starts 1.92 m high) is 2.67 m from the reach
    # frame (goals.reach_frame), beyond goals.max_distance_m = 2.5 -- a sanity bound on a goal's
    # distance from the base when it is sent, while in this experiment the base drives towards
    # the goal. The paper's experiment is in free space; plant.yaml's world holds the table of
    # Fig. 18 at x = 1.30..2.10 m, right where the base drives and the right TCP reaches (the
    # service sees it through the simulated ToF: its obstacle task pushed the robot back with up
    # to 100 N m, the right TCP ended 0.14 m short and stuck 0.12 m off its start pose on the way
    # back).
    return {"service": {"max_distance_m": 3.0}, "plant": {"world_objects": "[]"}}


def setup_fig17(robot):
    # The pushes are on the right TCP (the frame of model.yaml tcp_frames.right).
    return {"data": {"push_link": robot.tcp_frame("right", "fig17 pushes on the right TCP")}}


def setup_fig7(robot):
    pose = robot.scenario_pose("fig7", "start_pose")
    push_link = robot.scenario_names("fig7", "push_link", 1)[0]
    target_link = robot.scenario_names("fig7", "target_link", 1)[0]
    data = {"start_pose": pose, "push_link": push_link, "target_link": target_link,
            "point_m": robot.scenario_vector("fig7", "point_m", 3),
            "pair_hull_prefixes": robot.scenario_names("fig7", "pair_hull_prefixes", 2),
            **wheel_contacts(robot)}
    return {"data": data,
            "service": {"diagnostics_hz": 500},
            "plant": {"world_objects": "[]",
                      "ground_truth_links": flow(robot.tcp_frames() + [push_link, target_link]),
                      "initial_positions": flow(pose)},
            "watch": {"plant/contacts": "contacts.jsonl", "diagnostics": "diagnostics.jsonl"}}


def setup_fig11_13(robot):
    why = "fig11-13 drives the wheel modules"
    wheels = robot.wheels(why)
    # The wheels the commanded ICR passes: those within its sweep in the platform frame.
    low, high = FIG11_ICR_START - FIG11_TURN, FIG11_ICR_START
    passed = [w for w in wheels if low <= math.atan2(w["xy"][1], w["xy"][0]) <= high]
    if not passed:
        raise ScenarioError(f"{robot.model_yaml}: base_wheels: no wheel between "
                            f"{math.degrees(low):.0f} and {math.degrees(high):.0f} deg of the "
                            "platform's x axis, where fig11-13's ICR sweeps")
    data = {"wheels": wheels, "passed_wheels": [w["name"] for w in passed],
            "icr_radius": max(math.hypot(*w["xy"]) for w in passed) + FIG11_ICR_PASS_M}
    links = [w["leg_link"] for w in wheels] + [w["steer_link"] for w in wheels]
    return {"data": data,
            "service": {"diagnostics_hz": 200, "state_hz": 500},
            "plant": {"world_objects": "[]",
                      "ground_truth_links": flow(links),
                      "publish": "{obstacles_every_steps: 100, ground_truth_every_steps: 2,"
                                 " contacts_every_steps: 10}"},
            "watch": {"diagnostics": "diagnostics.jsonl"}}


def setup_fig18(robot):
    pose = robot.scenario_pose("fig18", "start_pose")
    edit = fig18_collision(robot.scenario_names("fig18", "hulls_not_repelled"),
                           robot.files["collision"])
    with open(robot.files["collision"]) as f:
        edit(f.read())  # each of them in obstacle_hulls, before anything starts
    data = {"start_pose": pose,
            "torso": robot.torso_link("fig18 sends a torso frame goal"),
            **wheel_contacts(robot)}
    return {"data": data,
            "service": {"diagnostics_hz": 100},
            "plant": {"world_objects": "[{name: table, shape: box, size_m: [%g, %g, %g], "
                                       "position_m: [%g, 0.0, %g]}]" % (
                          FIG18_TABLE["depth_m"], FIG18_TABLE["width_m"], FIG18_TABLE["top_z_m"],
                          FIG18_TABLE["front_x_m"] + 0.5 * FIG18_TABLE["depth_m"],
                          0.5 * FIG18_TABLE["top_z_m"]),
                      "initial_positions": flow(pose)},
            "files": {"collision": edit},
            "watch": {"plant/contacts": "contacts.jsonl", "diagnostics": "diagnostics.jsonl"}}


# Per scenario: a function of the robot package (robot.py) giving the scenario's robot data
# ("data", run.data for the scenario, evaluate.py and plot.py), the service.yaml and plant.yaml
# keys it replaces (each process runs with a copy in the output folder), the files of service.yaml
# it edits and the topics rwbc-echo writes to a file of the output folder. It raises ScenarioError
# (the file and the key) for data the package lacks, before anything is started.
SETUPS = {"fig16": setup_fig16, "fig17": setup_fig17, "fig7": setup_fig7,
          "fig11-13": setup_fig11_13, "fig18": setup_fig18}


def setup(scenario, robot):
    """The scenario's robot data and configuration for the robot package `robot` (SETUPS; {} for
    a scenario that needs neither), with "data" always present."""
    config = SETUPS[scenario](robot) if scenario in SETUPS else {}
    config.setdefault("data", {})
    return config


def base_pose(run):
    b = run.state()["base_pose"]
    return [b["x_m"], b["y_m"], b["theta_rad"]]


def scenario_reach_and_return(run):
    start = run.state()
    tcp = next(t for t in start["tcps"] if t["name"].startswith("right"))
    p0 = tcp["actual_pose"]["position_m"]
    q0 = tcp["actual_pose"]["orientation"]
    run.log(f"right TCP starts at [{p0['x']:.3f} {p0['y']:.3f} {p0['z']:.3f}]")
    run.tcp_goal("reach", [0.25, 0.0, 0.15], True, 3.0)
    run.wait_sim(0.5)
    run.tcp_goal("return", [p0["x"], p0["y"], p0["z"]], False, 3.0,
                 orientation=[q0["x"], q0["y"], q0["z"], q0["w"]])
    run.wait_sim(0.5)


def scenario_fig14(run):
    run.wait_sim(0.5)
    # The paper's step is forward (x), as in tests/closed_loop/controller/test_fig14_step.cpp.
    run.tcp_goal("step 0.2 m", [0.2, 0.0, 0.0], True, 0.0, interp="streamed")
    run.wait_sim(2.0)


def scenario_fig16(run):
    start = run.state()
    tcp = next(t for t in start["tcps"] if t["name"].startswith("right"))
    p0 = tcp["actual_pose"]["position_m"]
    q0 = tcp["actual_pose"]["orientation"]
    # 1 m forward (x) and back to the initial frame, as in the paper; the far goal needs
    # goals.max_distance_m 3.0 (setup_fig16). The return starts 1 s (plant time) after the forward
    # trajectory ends, as a planned experiment would, not when the service gives the far goal up
    # (it would abort it 3 s after the end: the impedance has no integrator and the latched left
    # TCP and base posture hold the base back, so more than the 1 cm tolerance remains); the far
    # goal is then preempted by the return. evaluate.fig16 judges it as the paper's Fig. 16.
    # The paper commands the right TCP only. The service latches every other reference in the
    # world at ACTIVATE, and a left hand held in the world at 500 N/m (level 1) holds the whole
    # body back: the right TCP then ends 0.14 m short of the far point (max error 0.156 m,
    # tests/closed_loop/controller/test_fig16_service.cpp). Here the left TCP impedance is
    # released by a live gain update, so the left arm rides along on its joint posture.
    run.gains("cartesian.left.weight=0")
    run.wait_sim(1.0)
    run.tcp_goal("1 m forward", [1.0, 0.0, 0.0], True, 6.0, must_succeed=False, wait="accepted")
    run.wait_sim(7.0)
    run.tcp_goal("back", [p0["x"], p0["y"], p0["z"]], False, 6.0,
                 orientation=[q0["x"], q0["y"], q0["z"], q0["w"]])
    run.wait_sim(1.0)


def scenario_fig17(run):
    # t = 0 well ahead in plant time: both rwbc-push clients start now, find the plant and write
    # their pushes, which the plant holds until their start times. The lock-step plant runs about
    # 2.6x faster than real time here, and the sim time read just before is already old when the
    # clients start: with t = 0 6 s ahead, a CI host under load (the container build beside it)
    # had the first push arrive 2.6 s after its start time. 20 s of plant time is ~8 s of wall
    # time for the clients to find the plant.
    t0 = run.sim_time() + 20.0
    link = run.data["push_link"]
    parallel(run, [(run.push, (label, t0 + float(label.split()[2]), force, duration, link))
                   for label, force, duration in FIG17_PUSHES])
    run.events.sort(key=lambda e: e["sim_time_s"])
    run.wait_sim(3.5)  # the last push's residual is read 2.5 s after its release


def parallel(run, calls):
    """Runs (function, args) pairs in threads (clients that must overlap); re-raises the first
    ScenarioError."""
    errors = []

    def call(function, args):
        try:
            function(*args)
        except ScenarioError as e:
            errors.append(e)

    threads = [threading.Thread(target=call, args=c) for c in calls]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]


def forearm_push_direction(run):
    """Unit vector (world) from the pushed forearm's push point towards the other forearm's
    (the point scenarios.yaml fig7.point_m in fig7.push_link and in fig7.target_link), from the
    plant's ground truth (the scenario's plant.yaml ground_truth_links)."""
    truth = run.ground_truth()
    push, target = run.data["push_link"], run.data["target_link"]
    points = {}
    for link in truth["links"]:
        if link["name"] in (push, target):
            points[link["name"]] = transform(link["pose"], run.data["point_m"])
    if len(points) != 2:
        raise ScenarioError(f"rwbc/plant/ground_truth lacks {push} / {target}")
    d = [b - a for a, b in zip(points[push], points[target])]
    n = math.sqrt(sum(v * v for v in d))
    return [v / n for v in d], n


def transform(pose, point):
    """pose (position_m, orientation quaternion) applied to a point of its frame."""
    q, p = pose["orientation"], pose["position_m"]
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return [p[a] + sum(r[i][j] * point[j] for j in range(3)) for i, a in enumerate("xyz")]


def scenario_fig7(run):
    """The left forearm pushed onto the right one in gravity-compensation mode, once per
    self-collision damping ratio; between the throws the arms are brought back to the crossed
    pose by a posture goal (the TCP impedances are off for the whole scenario)."""
    run.gains("cartesian.right.weight=0", "cartesian.left.weight=0")
    run.wait_sim(0.5)
    for i, zeta in enumerate(FIG7_ZETAS):
        if i > 0:
            run.command("activate")  # latches the references where the arms came to rest
            run.posture_goal(f"crossed pose {i}", 2.0, joints=run.data["start_pose"],
                             must_succeed=False)
            run.wait_sim(0.5)
        run.gains(f"self_collision.damping_ratio={zeta}", ramp_s=0.1)
        run.command("gravity-compensation")
        run.wait_sim(0.7)  # ramps.mode_s 0.5: the impedances ramped out
        direction, gap = forearm_push_direction(run)
        force = [FIG7_PUSH["force_n"] * v for v in direction]
        at = run.sim_time() + 3.0
        run.push(f"zeta {zeta}", at, [round(v, 3) for v in force], FIG7_PUSH["duration_s"],
                 link=run.data["push_link"], point=run.data["point_m"])
        applied = run.events[-1]["sim_time_s"]
        run.window(f"zeta = {zeta}", zeta=zeta, push_s=applied,
                   end_s=applied + FIG7_OBSERVE_S, push_points_gap_m=gap, force_n=force)
        run.wait_sim(max(0.0, applied + FIG7_OBSERVE_S - run.sim_time()))


def fig11_goal(start, icr_radius):
    """The base pose goal (odometry) whose ICR sweeps past the front wheels, from `start`, with
    the ICR icr_radius from the platform centre."""
    distance = icr_radius * FIG11_TURN
    # ICR c = z x v / omega: at FIG11_ICR_START in the platform frame, v is 90 deg behind it.
    heading = start[2] + FIG11_ICR_START - math.pi / 2
    return [start[0] + distance * math.cos(heading), start[1] + distance * math.sin(heading),
            start[2] + FIG11_TURN]


def scenario_fig11_13(run):
    """The ICR experiment, three times from the same start: ICR avoidance off, on, and on with
    leg repulsion; after each the base drives back slowly (ICR avoidance on, legs held)."""
    run.gains(*FIG11_GAINS, ramp_s=0.5)
    run.wait_sim(1.0)
    home = base_pose(run)
    for i, (label, icr, legs) in enumerate(FIG11_RUNS):
        run.gains(f"icr.weight={icr}", f"legs.weight={legs}", ramp_s=0.2)
        run.wait_sim(0.5)
        start = base_pose(run)
        goal = fig11_goal(start, run.data["icr_radius"])
        send_s = run.sim_time()
        result = run.posture_goal(label, FIG11_DURATION_S, base=goal, must_succeed=False)
        run.wait_sim(FIG11_SETTLE_S)
        run.window(label, icr=icr, legs=legs, send_s=send_s, end_s=run.sim_time(),
                   start=start, goal=goal, duration_s=FIG11_DURATION_S,
                   accepted_stamp_ns=result["accepted_stamp_ns"])
        run.gains("icr.weight=1", "legs.weight=0", ramp_s=0.2)
        run.wait_sim(0.5)
        run.posture_goal(f"back {i + 1}", 8.0, base=home, must_succeed=False)
        run.wait_sim(1.0)


def scenario_fig18(run):
    """Reach over the table while the base approaches it: right TCP, base, torso frame and left
    TCP on 10 s cubics."""
    run.gains(*FIG18_GAINS, ramp_s=0.5)
    run.wait_sim(1.0)
    start = run.state()
    tcps = {t["name"].split("_")[0]: t["actual_pose"] for t in start["tcps"]}
    q, p = tcps["right"]["orientation"], tcps["right"]["position_m"]
    half = FIG18_OBJECT["yaw_rad"] / 2  # the hand turned about world z: q_goal = q_z * q
    qz = [0.0, 0.0, math.sin(half), math.cos(half)]
    q_goal = quaternion_product(qz, [q["x"], q["y"], q["z"], q["w"]])
    target = [FIG18_TABLE["front_x_m"] + FIG18_OBJECT["behind_edge_m"], p["y"],
              FIG18_TABLE["top_z_m"] + FIG18_OBJECT["above_top_m"]]
    base0 = base_pose(run)
    base_goal = [base0[0] + FIG18_BASE_APPROACH_M, base0[1], base0[2]]
    # The body comes along (as the test's goals; held in the world, the level-2 torso spring and
    # the left TCP spring hold the body back): torso frame and left TCP 0.4 m towards the table.
    frame = run.data["torso"]
    torso = next((l["pose"] for l in run.ground_truth()["links"] if l["name"] == frame), None)
    if torso is None:
        raise ScenarioError(f"rwbc/plant/ground_truth lacks the torso frame {frame} (plant.yaml "
                            "ground_truth_links)")
    tp, tq = torso["position_m"], torso["orientation"]
    torso_goal = ([tp["x"] + FIG18_BASE_APPROACH_M, tp["y"], tp["z"]],
                  [tq["x"], tq["y"], tq["z"], tq["w"]])
    lp, lq = tcps["left"]["position_m"], tcps["left"]["orientation"]
    left_goal = [lp["x"] + FIG18_BASE_APPROACH_M, lp["y"], lp["z"]]
    send_s = run.sim_time()
    parallel(run, [
        (run.posture_goal, ("base approach", FIG18_DURATION_S, base_goal, None, "cubic", False,
                            "accepted", torso_goal)),
        (run.tcp_goal, ("reach", target, False, FIG18_DURATION_S, "cubic", q_goal, "right",
                        False, "accepted")),
        (run.tcp_goal, ("left along", left_goal, False, FIG18_DURATION_S, "cubic",
                        [lq["x"], lq["y"], lq["z"], lq["w"]], "left", False, "accepted"))])
    run.wait_sim(FIG18_DURATION_S + FIG18_SETTLE_S)
    run.window("reach", send_s=send_s, end_s=run.sim_time(), target=target, q_goal=q_goal,
               base_goal=base_goal, base_start=base0)


def quaternion_product(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


SCENARIO_FUNCTIONS = {
    "reach-and-return": scenario_reach_and_return,
    "fig14": scenario_fig14,
    "fig16": scenario_fig16,
    "fig17": scenario_fig17,
    "fig7": scenario_fig7,
    "fig11-13": scenario_fig11_13,
    "fig18": scenario_fig18,
}
SCENARIOS = tuple(SCENARIO_FUNCTIONS)
