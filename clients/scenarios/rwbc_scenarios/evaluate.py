"""The figures and checks of each scenario, from what it recorded (state.csv, diagnostics.csv,
ground_truth.csv, rwbc-echo's JSON lines, windows.json). Each check's limit is the paper's
statement or the in-process closed-loop test's bound it restates, not a value tuned to pass."""

import math
import os

from .data import read_json, read_json_lines, unwrap, yaw
from .scenarios import FIG11_ICR_START, FIG11_SETTLE_S, FIG11_TURN, FIG17_PUSHES

def fig16(run, rec):
    """The paper's Fig. 16 in figures, from state.csv: tracking error while the right TCP moves,
    base travel, and the null-space reconfiguration (the upper body ends in another
    configuration although the right TCP is back at its start pose). Limits as in
    tests/closed_loop/controller/test_paper_figures.cpp (Fig16OneMetreForwardAndBack)."""
    state = rec["state"]
    # Goal ids are exact integers in state.csv (time-based, ~1e17: not representable as floats).
    ids = [int(g["goal_id"]) for g in run.goal_results if g.get("goal_id")]
    rows = [i for i, v in enumerate(state.get("right_goal_id", [])) if v in ids]
    if len(ids) < 2 or not rows:
        run.check("fig16 goals in rwbc/state", len(rows), "> 0 rows", False,
                  note="the goals' ids never appear in the recorded state")
        return
    first, last = rows[0], len(state["step"]) - 1
    initial = max(first - 1, 0)
    err = state["right_pos_err"][first:]
    run.check("right TCP max tracking error (forward and back)", max(err), 0.15, max(err) < 0.15,
              "m", "desired - actual, rwbc/state")
    forward = [i for i in rows if state["right_goal_id"][i] == ids[0]]
    if forward:
        run.check("right TCP error at the far point (end of the forward goal)",
                  state["right_pos_err"][forward[-1]], "reported", True, "m",
                  "when the return preempted it: a PD impedance; the base posture holds the "
                  "base back")
    left = state.get("left_pos_err", [])[first:]
    if left:
        run.check("left TCP max distance from its start (impedance released)", max(left),
                  "reported", True, "m")
    travel = max(abs(x - state["base_x"][initial]) for x in state["base_x"][first:])
    run.check("base travel in x", travel, "> 0.1", travel > 0.1, "m", "the base has to move")
    joints = [c for c in state if c.startswith("q_")]
    reconfiguration = math.sqrt(sum((state[c][last] - state[c][initial]) ** 2 for c in joints))
    run.check("|q_final - q_initial| of the upper body", reconfiguration, "> 0.05",
              reconfiguration > 0.05, "rad", f"{len(joints)} joints: null-space reconfiguration")


def goal_rows(run, state, label):
    """Indices of the state rows that carry the right-TCP goal `label` (by goal id)."""
    ids = [int(g["goal_id"]) for g in run.goal_results if g["label"] == label and
           g.get("goal_id")]
    return [i for i, v in enumerate(state.get("right_goal_id", [])) if ids and v == ids[0]]


def fig14(run, rec):
    """The paper's Fig. 14 in figures (issue 4, tests/closed_loop/controller/test_fig14_step.cpp):
    after the 0.2 m step the position error is within 1 cm of its final value by 0.5 s and stays
    there; overshoot and steady-state error are reported."""
    state = rec["state"]
    rows = goal_rows(run, state, "step 0.2 m")
    if not rows:
        run.check("fig14 step in rwbc/state", 0, "> 0 rows", False,
                  note="the step goal's id never appears in the recorded state")
        return
    # The state carries the goal's id until it succeeds; the set-point stays to the end.
    rows = range(rows[0], len(state["t_s"]))
    t, e, ex = state["t_s"], state["right_pos_err"], state["right_ex"]
    t0 = t[rows[0]]
    tail = [e[i] for i in rows if t[i] >= t[rows[-1]] - 0.3]
    final = sum(tail) / len(tail)
    late = [abs(e[i] - final) for i in rows if t[i] >= t0 + 0.5]
    settle = max(late) if late else math.nan
    run.check("max |e - e_final| after 0.5 s", settle, 0.01, settle < 0.01, "m",
              "position error desired - actual, from the first state row of the step")
    overshoot = max(0.0, -min(ex[i] for i in rows))
    run.check("overshoot in x", overshoot, "reported", True, "m", "paper: noticeable")
    run.check("steady-state error", final, "reported", True, "m",
              "mean over the last 0.3 s: a PD impedance has no integrator")


def fig17(run, rec):
    """The paper's Fig. 17 in figures (issue 4, tests/closed_loop/controller/test_paper_figures.cpp
    Fig17PushesOnTheRightTcp): at the end of each push the right TCP is deflected within 20 % of
    F / K_t, and 2.5 s after the release it is back within 1 cm and 1 degree."""
    state = rec["state"]
    k_t = 500.0  # controller.yaml's cartesian.right.stiffness_translational
    pushes = [e for e in run.events if e["label"].startswith("push")]
    if len(pushes) != len(FIG17_PUSHES):
        run.check("fig17 pushes applied", len(pushes), len(FIG17_PUSHES), False)
        return
    t, e, r = state["t_s"], state["right_pos_err"], state["right_rot_err"]

    def at(time_s):
        i = min(range(len(t)), key=lambda k: abs(t[k] - time_s))
        return e[i], r[i], abs(t[i] - time_s)

    for event, (label, force, duration) in zip(pushes, FIG17_PUSHES):
        expected = math.sqrt(sum(f * f for f in force)) / k_t
        deflection, _, gap = at(event["sim_time_s"] + duration)
        rel = (deflection - expected) / expected
        run.check(f"push '{label}' deflection vs F/K = {expected:.4f} m", rel, "within 20 %",
                  abs(rel) <= 0.2 and gap < 0.05, "1", f"{deflection:.4f} m at the push's end")
        residual, rot, gap = at(event["sim_time_s"] + duration + 2.5)
        run.check(f"push '{label}' residual 2.5 s after the release", residual, 0.01,
                  residual < 0.01 and math.degrees(rot) < 1.0 and gap < 0.05, "m",
                  f"orientation {math.degrees(rot):.3f} deg (limit 1 deg)")



# ---- helpers ---------------------------------------------------------------------------------

def rows_between(cols, t_from, t_to, key="t_s"):
    """Indices of the rows with key (plant time: t_s of state.csv and ground_truth.csv,
    t_sim_s of diagnostics.csv, whose t_s is the wall clock) in [t_from, t_to]."""
    return [i for i, t in enumerate(cols.get(key, [])) if t_from <= t <= t_to]


def robot_contacts(contacts, t_from, t_to, dt, wheel_links):
    """Contacts of rwbc/plant/contacts samples in [t_from, t_to] that are not a wheel (a link of
    wheel_links: model.yaml base_wheels) on the floor (as tests/integration/service/
    test_safety.cpp counts them): {"a / b": samples}."""
    wheel_links = set(wheel_links)
    seen = {}
    for sample in contacts:
        if not t_from <= sample.get("step", 0) * dt <= t_to:
            continue
        for c in sample.get("contacts", []):
            a, b = c.get("link_a", ""), c.get("link_b", "")
            if b == "world" and a in wheel_links:
                continue
            seen[f"{a} / {b}"] = seen.get(f"{a} / {b}", 0) + 1
    return seen


def cubic(tau):
    tau = min(1.0, max(0.0, tau))
    return tau * tau * (3.0 - 2.0 * tau)


# ---- Fig. 7 ----------------------------------------------------------------------------------

def fig7_series(rec, windows, dt, prefixes):
    """Per throw: the closest left-right arm pair's distance over time (rwbc/diagnostics'
    active_collision_pairs, reported while inside d0: a hull whose name starts with prefixes[0]
    and one with prefixes[1], scenarios.yaml fig7.pair_hull_prefixes), the self-collision task's
    torque norm and the smallest self-collision distance (diagnostics.csv), times from the push's
    start."""
    diag, pairs = rec["diag"], rec.get("diag_json", [])
    first, second = prefixes
    out = []
    for w in windows:
        t0, t1 = w["push_s"], w["end_s"]
        per_pair = {}
        for sample in pairs:
            t = sample.get("step", 0) * dt
            if not t0 - 0.05 <= t <= t1:
                continue
            for p in sample.get("active_collision_pairs", []):
                a, b = p["link_a"], p["link_b"]
                if b.startswith(first) and a.startswith(second):
                    a, b = b, a
                if a.startswith(first) and b.startswith(second):
                    per_pair.setdefault(f"{a} / {b}", []).append((t - t0, p["distance_m"]))
        closest = min(per_pair, key=lambda k: min(d for _, d in per_pair[k]), default=None)
        rows = rows_between(diag, t0 - 0.05, t1, "t_sim_s")
        out.append({"zeta": w["zeta"], "pair": closest,
                    "pair_distance": sorted(per_pair.get(closest, [])),
                    "t": [diag["t_sim_s"][i] - t0 for i in rows],
                    "torque": [diag["task_self_collision_torque_nm"][i] for i in rows],
                    "min_distance": [diag["min_self_collision_distance_m"][i] for i in rows]})
    return out


def speeds(series, span_s=0.01):
    """(t, dd/dt) over at least span_s (the diagnostics' distance sampled every 2 ms)."""
    out, j = [], 0
    for i, (t, d) in enumerate(series):
        while j < i and t - series[j][0] > span_s:
            j += 1
        if t - series[j][0] >= 0.5 * span_s:
            out.append((t, (d - series[j][1]) / (t - series[j][0])))
    return out


def fig7_throw(s):
    """Closest approach, approach and rebound speeds, peak torque of one throw."""
    d = s["pair_distance"]
    r = {"zeta": s["zeta"], "pair": s["pair"], "min_pair": min((v for _, v in d), default=math.nan),
         "min_all": min(s["min_distance"], default=math.nan),
         "peak_torque": max(s["torque"], default=math.nan)}
    v = speeds(d)
    t_min = min(d, key=lambda x: x[1])[0] if d else math.inf
    r["approach"] = -min((x for t, x in v if t <= t_min), default=math.nan)
    r["rebound"] = max((x for t, x in v if t > t_min), default=0.0)
    return r


def fig7(run, rec):
    """Paper Fig. 7 through the processes (tests/closed_loop/collision/test_fig7_collision.cpp):
    every hull distance > 0 for every zeta, the push reaches d0 = 0.15 m, no contact of the arms
    in the plant; the most damped throw rebounds at most 0.7 times as fast as the undamped one
    (the test's bound) and needs less repulsion (the paper: "a higher damping requires lower
    repulsive forces in general"; here the self-collision task's torque norm, the per-pair
    forces are not published)."""
    dt = run.args.dt
    throws = [fig7_throw(s) for s in fig7_series(rec, run.windows, dt,
                                                 run.data["pair_hull_prefixes"])]
    run.figures = {"throws": throws}
    if len(throws) < 2:
        run.check("fig7 throws recorded", len(throws), ">= 2", False)
        return
    for w, r in zip(run.windows, throws):
        z = f"zeta {r['zeta']}"
        run.check(f"{z}: min self-collision distance", r["min_all"], "> 0", r["min_all"] > 0,
                  "m", f"rwbc/diagnostics; closest arm pair {r['pair']}")
        run.check(f"{z}: closest left-right arm pair", r["min_pair"], "< 0.15",
                  r["min_pair"] < 0.15, "m", "the push reaches the activation zone d0")
        touching = robot_contacts(rec.get("contacts", []), w["push_s"], w["end_s"], dt,
                                  run.data["wheel_links"])
        run.check(f"{z}: plant contacts (not wheel-floor)", sum(touching.values()), "0",
                  not touching, "samples", ", ".join(sorted(touching)))
        run.check(f"{z}: approach / rebound speed", r["rebound"], "reported", True, "m/s",
                  f"approach {r['approach']:.3f} m/s; peak |tau_self_collision| "
                  f"{r['peak_torque']:.1f} N m")
    first, last = throws[0], throws[-1]
    run.check(f"rebound zeta {last['zeta']} / zeta {first['zeta']}",
              last["rebound"] / first["rebound"] if first["rebound"] > 0 else math.nan,
              "<= 0.7", last["rebound"] <= 0.7 * first["rebound"], "1",
              f"{last['rebound']:.3f} vs {first['rebound']:.3f} m/s")
    run.check(f"peak |tau_self_collision| zeta {last['zeta']} / zeta {first['zeta']}",
              last["peak_torque"] / first["peak_torque"], "< 1",
              last["peak_torque"] < first["peak_torque"], "1",
              f"{last['peak_torque']:.1f} vs {first['peak_torque']:.1f} N m")


# ---- Figs. 11-13 -----------------------------------------------------------------------------

ICR_LENGTH_SCALE = 0.4  # controller.yaml icr.length_scale: h = (-v_y, v_x, L w) / |.|


def motion_start(diag, w):
    """Plant time at which the base pose goal began: the service stamps its ACCEPTED answer with
    its wall clock, and diagnostics.csv holds both clocks (t_s wall, step plant)."""
    wall = w.get("accepted_stamp_ns", 0) * 1e-9
    rows = rows_between(diag, w["send_s"], w["end_s"], "t_sim_s")
    if not wall or not rows:
        return math.nan
    i = min(rows, key=lambda k: abs(diag["t_s"][k] - wall))
    return diag["t_sim_s"][i] + (wall - diag["t_s"][i])  # lock-step: ~2x faster than wall


def base_truth(truth, i):
    return (truth["base_x"][i], truth["base_y"][i],
            yaw(*(truth[f"base_q{c}"][i] for c in "xyzw")))


def nominal_world(w, t0, truth, state):
    """The goal's nominal base pose at plant time t (odometry goal, cubic, linear in x, y,
    theta) in the world: the odometry frame placed on the ground truth at the start."""
    i0 = min(range(len(truth["t_s"])), key=lambda i: abs(truth["t_s"][i] - t0))
    j0 = min(range(len(state["t_s"])), key=lambda i: abs(state["t_s"][i] - t0))
    gx, gy, gth = base_truth(truth, i0)
    ox, oy, oth = state["base_x"][j0], state["base_y"][j0], state["base_theta"][j0]
    rot = gth - oth
    s0, g = w["start"], w["goal"]

    def at(t):
        s = cubic((t - t0) / w["duration_s"])
        x, y = s0[0] + s * (g[0] - s0[0]) - ox, s0[1] + s * (g[1] - s0[1]) - oy
        return (gx + math.cos(rot) * x - math.sin(rot) * y,
                gy + math.sin(rot) * x + math.cos(rot) * y)
    return at


def steering(truth, rows, wheels):
    """Per wheel: (t, measured steering rate) from the steer links' yaw relative to the base's
    (ground truth), differenced over two samples."""
    t = [truth["t_s"][i] for i in rows]
    base = unwrap([base_truth(truth, i)[2] for i in rows])
    out = {}
    for w in wheels:
        link = w["steer_link"]
        angle = unwrap([yaw(*(truth[f"{link}_q{c}"][i] for c in "xyzw")) for i in rows])
        rel = [a - b for a, b in zip(angle, base)]
        out[w["name"]] = [(t[k], (rel[k + 1] - rel[k - 1]) / (t[k + 1] - t[k - 1]))
                     for k in range(1, len(t) - 1)]
    return out


def legs(truth, rows, wheels):
    """Per wheel: leg extension (m, + outward) along its radial axis, from the leg link's
    position in the base frame (ground truth)."""
    out = {}
    for w in wheels:
        (wx, wy), link = w["xy"], w["leg_link"]
        n = math.hypot(wx, wy)
        values = []
        for i in rows:
            bx, by, th = base_truth(truth, i)
            dx, dy = truth[f"{link}_x"][i] - bx, truth[f"{link}_y"][i] - by
            lx, ly = math.cos(th) * dx + math.sin(th) * dy, -math.sin(th) * dx + math.cos(th) * dy
            values.append(((lx - wx) * wx + (ly - wy) * wy) / n)
        out[w["name"]] = values
    return out


def icr_track(state, w, t0, icr_radius):
    """(t, c_x, c_y, nominal c_x, nominal c_y) of the ICR of the measured base twist (odometry,
    platform frame: c = (-v_y, v_x) / omega) while the goal's time law is between 10 % and 100 %
    of its duration. commanded_icr gives the ICR the controller commands (as the in-process test
    evaluates it)."""
    out = []
    for i in rows_between(state, t0 + 0.1 * w["duration_s"], t0 + w["duration_s"]):
        vx, vy, om = state["base_vx"][i], state["base_vy"][i], state["base_vtheta"][i]
        if abs(om) < 1e-3:
            continue
        t = state["t_s"][i]
        phi = FIG11_ICR_START - FIG11_TURN * cubic((t - t0) / w["duration_s"])
        out.append((t, -vy / om, vx / om,
                    icr_radius * math.cos(phi), icr_radius * math.sin(phi)))
    return out


def demanded(rec, w, t0, dt, names):
    """Per wheel: (t, |beta_dot|) the controller's commanded base motion needs
    (Diagnostics.steering_rates_rad_per_s, rwbc-echo's diagnostics.jsonl) from the goal's start
    to FIG11_SETTLE_S after its end (the span of the measured rates); `names` the wheels in the
    controller's order (model.yaml base_wheels)."""
    out = {name: [] for name in names}
    for sample in rec.get("diag_json", []):
        t = sample.get("step", 0) * dt
        rates = sample.get("steering_rates_rad_per_s") or []
        if t0 <= t <= min(w["end_s"], t0 + w["duration_s"] + FIG11_SETTLE_S) and \
                len(rates) == len(names):
            for name, r in zip(names, rates):
                out[name].append((t, abs(r)))
    return out


def commanded_icr(rec, w, t0, dt, icr_radius):
    """(t, c_x, c_y, nominal c_x, nominal c_y, singularity angle) of the commanded ICR
    (Diagnostics.icr_sphere h = (-v_y, v_x, L w) / |.| in the base frame: c = L (h_x, h_y) / h_z)
    while the goal's time law is between 10 % and 100 % of its duration (as icr_track)."""
    out = []
    for sample in rec.get("diag_json", []):
        t = sample.get("step", 0) * dt
        h = sample.get("icr_sphere") or {}
        if not t0 + 0.1 * w["duration_s"] <= t <= t0 + w["duration_s"]:
            continue
        if abs(h.get("z", 0.0)) < 1e-3:
            continue  # at rest (zero) or the ICR at infinity (pure translation)
        phi = FIG11_ICR_START - FIG11_TURN * cubic((t - t0) / w["duration_s"])
        out.append((t, ICR_LENGTH_SCALE * h["x"] / h["z"], ICR_LENGTH_SCALE * h["y"] / h["z"],
                    icr_radius * math.cos(phi), icr_radius * math.sin(phi),
                    sample.get("icr_singularity_distance", math.nan)))
    return out


def fig11_motion(rec, w, dt, data):
    """The figures of one base motion: steering-rate peaks (measured at the plant, demanded by
    the controller), path deviation from the nominal, ICR deviation and closest ICR-wheel
    distance, leg extensions; and the series the plot draws."""
    state, diag, truth = rec["state"], rec["diag"], rec["truth"]
    t0 = motion_start(diag, w)
    t_end = t0 + w["duration_s"] + FIG11_SETTLE_S
    rows = rows_between(truth, t0, min(t_end, w["end_s"]))
    nominal = nominal_world(w, t0, truth, state)
    path = [(truth["t_s"][i], truth["base_x"][i], truth["base_y"][i], *nominal(truth["t_s"][i]))
            for i in rows]
    dev = [math.hypot(x - nx, y - ny) for _, x, y, nx, ny in path]
    # Peaks after the wheels' first alignment (they start at 0 and turn in at the plant's limit
    # as the motion begins; the test skips its first 1.2 s likewise).
    settled = t0 + 0.15 * w["duration_s"]
    wheels, radius = data["wheels"], data["icr_radius"]
    wheels_xy = [wheel["xy"] for wheel in wheels]
    rates = steering(truth, rows, wheels)
    icr = icr_track(state, w, t0, radius)
    leg = legs(truth, rows, wheels)
    demand = demanded(rec, w, t0, dt, [wheel["name"] for wheel in wheels])
    cicr = commanded_icr(rec, w, t0, dt, radius)
    # The demanded rates while the nominal motion runs, after the wheels' first alignment: past
    # its end the base is at rest and the command is the springs' residual, whose ICR direction
    # (and the rate it "needs") is undefined (hundreds of rad/s at a few mm/s).
    moving = [r for v in demand.values() for t, r in v if settled <= t <= t0 + w["duration_s"]]
    m = {"label": w["label"], "t0": t0, "path": path, "rates": rates, "icr": icr, "legs": leg,
         "demand": demand, "commanded_icr": cicr,
         "peak_demand": max(moving, default=math.nan),
         "peak_demand_wheel": {k: max((r for t, r in v if settled <= t <= t0 + w["duration_s"]),
                                      default=math.nan) for k, v in demand.items()},
         "rms_commanded_icr": math.sqrt(sum((x - nx) ** 2 + (y - ny) ** 2
                                            for _, x, y, nx, ny, _ in cicr) / len(cicr))
         if cicr else math.nan,
         "min_commanded_icr_wheel": min((math.hypot(x - wx, y - wy) for _, x, y, _, _, _ in cicr
                                         for wx, wy in wheels_xy), default=math.nan),
         "min_singularity_angle": min((a for *_, a in cicr if a > 0), default=math.nan),
         "leg_t": [truth["t_s"][i] - t0 for i in rows],
         "rms_path": math.sqrt(sum(d * d for d in dev) / len(dev)) if dev else math.nan,
         "max_path": max(dev, default=math.nan),
         "peak_measured": max((abs(r) for v in rates.values() for t, r in v if t >= settled),
                              default=math.nan),
         "rms_icr": math.sqrt(sum((x - nx) ** 2 + (y - ny) ** 2 for _, x, y, nx, ny in icr)
                              / len(icr)) if icr else math.nan,
         "min_icr_wheel": min((math.hypot(x - wx, y - wy) for _, x, y, _, _ in icr
                               for wx, wy in wheels_xy), default=math.nan),
         "max_leg": {k: max((abs(x) for x in v), default=math.nan) for k, v in leg.items()},
         "leg_bounds": (min((min(v) for v in leg.values() if v), default=math.nan),
                        max((max(v) for v in leg.values() if v), default=math.nan)),
         "leg_range": max((max(v) - min(v) for v in leg.values() if v), default=math.nan)}
    return m


def fig11_13(run, rec):
    """Paper Figs. 11-13 through the processes, with the bounds of
    tests/closed_loop/base/test_fig11_13_icr.cpp that can be measured here: without ICR
    avoidance the motion saturates the plant's steering (>= 4.99 rad/s); with it the measured
    peak stays below 4.9 rad/s, the ICR keeps twice as far from the wheels, the path deviation
    stays below 1.2 times; the demanded steering peak (Diagnostics.steering_rates_rad_per_s) with
    ICR avoidance stays below 4.9 rad/s and half that without, and the commanded ICR
    (Diagnostics.icr_sphere) keeps twice as far from the wheels; Fig. 13: with leg repulsion the
    ICR and path deviations are lower than with the legs held (the paper: -32 %), the legs move
    (> 5 mm) within their URDF limits."""
    motions = [fig11_motion(rec, w, run.args.dt, run.data) for w in run.windows]
    run.figures = {"motions": motions}
    if len(motions) != 3:
        run.check("fig11-13 motions recorded", len(motions), 3, False)
        return
    off, on, legs_on = motions
    for m in motions:
        run.check(f"{m['label']}: path deviation rms", m["rms_path"], "reported", True, "m",
                  f"max {m['max_path']:.4f} m (ground truth vs the nominal); steering peak "
                  f"measured {m['peak_measured']:.2f} rad/s; ICR deviation rms "
                  f"{m['rms_icr']:.4f} m; closest ICR-wheel {m['min_icr_wheel']:.4f} m; legs "
                  f"{1000 * m['leg_bounds'][0]:.1f}..{1000 * m['leg_bounds'][1]:.1f} mm")
        run.check(f"{m['label']}: demanded steering peak", m["peak_demand"], "reported", True,
                  "rad/s", " ".join(m["peak_demand_wheel"]) + " " + " ".join(
                      f"{v:.2f}" for v in m["peak_demand_wheel"].values())
                  + f"; commanded ICR: deviation rms {m['rms_commanded_icr']:.4f} m, closest "
                  f"wheel {m['min_commanded_icr_wheel']:.4f} m, closest singularity "
                  f"{m['min_singularity_angle']:.4f} rad on the sphere")
    run.check("ICR off: measured steering peak (saturated)", off["peak_measured"], ">= 4.99",
              off["peak_measured"] >= 4.99, "rad/s", "plant limit 5 rad/s")
    run.check("ICR on: measured steering peak", on["peak_measured"], "< 4.9",
              on["peak_measured"] < 4.9, "rad/s")
    run.check("ICR on: demanded steering peak", on["peak_demand"], "< 4.9", on["peak_demand"] < 4.9,
              "rad/s", "Diagnostics.steering_rates_rad_per_s while the nominal motion runs")
    run.check("ICR on / off: demanded steering peak", on["peak_demand"] / off["peak_demand"],
              "< 0.5", on["peak_demand"] < 0.5 * off["peak_demand"], "1",
              f"{on['peak_demand']:.2f} vs {off['peak_demand']:.2f} rad/s")
    run.check("ICR on / off: closest ICR-wheel distance", on["min_icr_wheel"] /
              off["min_icr_wheel"], "> 2", on["min_icr_wheel"] > 2 * off["min_icr_wheel"], "1",
              f"{on['min_icr_wheel']:.4f} vs {off['min_icr_wheel']:.4f} m (ICR of the measured "
              "twist)")
    run.check("ICR on / off: closest commanded ICR-wheel distance", on["min_commanded_icr_wheel"] /
              off["min_commanded_icr_wheel"], "> 2",
              on["min_commanded_icr_wheel"] > 2 * off["min_commanded_icr_wheel"], "1",
              f"{on['min_commanded_icr_wheel']:.4f} vs {off['min_commanded_icr_wheel']:.4f} m "
              "(Diagnostics.icr_sphere, as the in-process test)")
    run.check("ICR on / off: path deviation rms", on["rms_path"] / off["rms_path"], "< 1.2",
              on["rms_path"] < 1.2 * off["rms_path"], "1")
    icr_change = legs_on["rms_icr"] / on["rms_icr"] - 1.0
    path_change = legs_on["rms_path"] / on["rms_path"] - 1.0
    run.check("Fig. 13: ICR deviation, legs on vs held", 100 * icr_change, "< 0 %",
              icr_change < 0, "%", "ICR of the measured twist; in-process test -18 % (commanded "
              "ICR), paper -32 %")
    commanded_change = legs_on["rms_commanded_icr"] / on["rms_commanded_icr"] - 1.0
    run.check("Fig. 13: commanded ICR deviation, legs on vs held", 100 * commanded_change,
              "< 0 %", commanded_change < 0, "%", "Diagnostics.icr_sphere; in-process test -18 %, "
              "paper -32 %")
    run.check("Fig. 13: path deviation, legs on vs held", 100 * path_change, "< 0 %",
              path_change < 0, "%", "in-process test -4 %, paper -32 %")
    low, high = legs_on["leg_bounds"]
    largest = max(legs_on["max_leg"].values())
    run.check("Fig. 13: largest leg motion, legs on", largest, "> 0.005, within -0.05..0.10",
              largest > 0.005 and low >= -0.05 - 1e-6 and high <= 0.10 + 1e-6, "m",
              f"{1000 * low:.1f}..{1000 * high:.1f} mm, ground truth of the leg links")
    run.check("legs held: largest leg motion", max(on["max_leg"].values()), "< 0.005",
              max(on["max_leg"].values()) < 0.005, "m", "ground truth of the leg links")


# ---- Fig. 18 ---------------------------------------------------------------------------------

def quaternion_angle(a, b):
    dot = abs(sum(x * y for x, y in zip(a, b)))
    return 2.0 * math.acos(min(1.0, dot))


def fig18(run, rec):
    """Paper Fig. 18 through the processes, with the bounds of
    tests/closed_loop/collision/test_fig18_table_reach.cpp: every obstacle distance > 0, no
    contact with the table (nor of the robot with itself), the TCP at the object within 1 cm and
    0.01 rad, and the base held back by the table (more than 3 cm; the test compares with a run
    without the table, here with the base pose goal)."""
    if not run.windows:
        run.check("fig18 reach recorded", 0, 1, False)
        return
    w = run.windows[0]
    state, diag = rec["state"], rec["diag"]
    rows = rows_between(diag, w["send_s"], w["end_s"], "t_sim_s")
    d_obst = min((diag["min_obstacle_distance_m"][i] for i in rows), default=math.nan)
    d_self = min((diag["min_self_collision_distance_m"][i] for i in rows), default=math.nan)
    peak = max((diag["task_obstacles_torque_nm"][i] for i in rows), default=math.nan)
    active = sum(1 for i in rows if diag["task_obstacles_active"][i] > 0.5)
    run.check("min obstacle distance", d_obst, "> 0", d_obst > 0, "m",
              f"rwbc/diagnostics (the plant's simulated ToF of the table); obstacle task "
              f"active in {active} of {len(rows)} samples, peak |tau| {peak:.1f} N m")
    run.check("min self-collision distance", d_self, "> 0", d_self > 0, "m")
    touching = robot_contacts(rec.get("contacts", []), w["send_s"], w["end_s"], run.args.dt,
                              run.data["wheel_links"])
    run.check("plant contacts (not wheel-floor)", sum(touching.values()), "0", not touching,
              "samples", ", ".join(sorted(touching)))
    last = rows_between(state, w["send_s"], w["end_s"])[-1]
    p = [state[f"right_{c}"][last] for c in "xyz"]
    q = [state[f"right_q{c}"][last] for c in "xyzw"]
    err = math.dist(p, w["target"])
    rot = quaternion_angle(q, w["q_goal"])
    run.check("final right TCP position error", err, "<= 0.01", err <= 0.01, "m",
              f"at [{', '.join(f'{v:.3f}' for v in p)}], object at "
              f"[{', '.join(f'{v:.3f}' for v in w['target'])}]")
    run.check("final right TCP orientation error", rot, "<= 0.01", rot <= 0.01, "rad")
    srows = rows_between(state, w["send_s"], w["end_s"])
    max_x = max(state["base_x"][i] for i in srows)
    short = w["base_goal"][0] - max_x
    run.check("base held back from its goal", short, "> 0.03", short > 0.03, "m",
              f"base x max {max_x:.3f} m (odometry), goal {w['base_goal'][0]:.3f} m, "
              f"final {state['base_x'][last]:.3f} m")
    run.figures = {"rows": rows, "srows": srows, "target": w["target"]}


EVALUATIONS = {"fig14": fig14, "fig16": fig16, "fig17": fig17, "fig7": fig7,
               "fig11-13": fig11_13, "fig18": fig18}


def load(out_dir, dt=0.001):
    """Everything a scenario folder holds for the evaluations and plots. diagnostics.csv's t_s
    is the service's wall clock: t_sim_s is its plant time, step * dt."""
    from .data import recorded
    state, diag, truth = recorded(out_dir)
    if diag.get("step"):
        diag["t_sim_s"] = [s * dt for s in diag["step"]]
    return {"state": state, "diag": diag, "truth": truth,
            "diag_json": read_json_lines(os.path.join(out_dir, "diagnostics.jsonl")),
            "contacts": read_json_lines(os.path.join(out_dir, "contacts.jsonl")),
            "windows": read_json(os.path.join(out_dir, "windows.json"), []),
            "events": read_json(os.path.join(out_dir, "events.json"), [])}
