"""The summary of a scenario: printed and written to summary.json."""

import json
import math
import os
import signal

from .data import percentile, read_json
from .evaluate import EVALUATIONS, load


def collect(run, wall_s, plots, rec):
    """The summary's figures: goals, loop rate, compute time, recorder and plant statistics."""
    state, diag = rec["state"], rec["diag"]
    record = read_json(os.path.join(run.out_dir, "record_summary.json"), {})
    plant = {}
    try:
        with open(os.path.join(run.out_dir, "plant_stats.txt")) as f:
            plant = {k: float(v) for k, v in (line.split() for line in f if line.strip())}
    except (OSError, ValueError):
        pass
    s = {"scenario": run.scenario, "domain": run.args.domain, "output": run.out_dir,
         "goals": run.goal_results, "plots": plots, "wall_time_s": wall_s}
    if state.get("step"):
        steps = state["step"][-1] - state["step"][0]
        s["state_samples"] = len(state["step"])
        s["control_steps"] = int(steps)
        s["sim_time_s"] = steps * run.args.dt
        s["steps_per_wall_s"] = steps / wall_s if wall_s > 0 else math.nan
        s["final_errors"] = {c[:-len("_pos_err")]: {
            "position_m": state[c][-1],
            "orientation_rad": state[c[:-len("_pos_err")] + "_rot_err"][-1]}
            for c in state if c.endswith("_pos_err")}
    if diag.get("compute_time_s"):
        ct = diag["compute_time_s"]
        s["compute_time_s"] = {"median": percentile(ct, 0.5), "p99": percentile(ct, 0.99),
                               "max": max(diag.get("compute_time_max_s", ct))}
    if record:
        s["record"] = {k: {"received": v["received"], "expected": v["expected"],
                           "missing": v["missing"]} for k, v in record.items()}
    if plant:
        s["plant"] = plant
    return s


def print_goals_and_checks(run, s):
    for g in run.goal_results:
        if g.get("wait") == "accepted":
            reached = "ACCEPTED" if g["reached"] else "NOT ACCEPTED"  # not followed to its end
        else:
            reached = "REACHED" if g["reached"] else \
                "NOT REACHED" if g["required"] else "not reached (optional)"
        print(f"  goal {g['label']:<14} {reached:<12} "
              f"{g['status']:<10} position error {1000 * g['position_error_m']:8.2f} mm, "
              f"orientation error {g['orientation_error_rad']:.4f} rad"
              + (f"  ({g['reason']})" if g["reason"] else ""))
    for c in run.checks:
        value = f"{c['value']:.4f}" if isinstance(c["value"], float) else str(c["value"])
        print(f"  check {c['name']}: {value} {c['unit']} (limit {c['limit']}) "
              f"{'ok' if c['ok'] else 'FAILED'}" + (f"  ({c['note']})" if c["note"] else ""))
    for name, e in s.get("final_errors", {}).items():
        print(f"  final {name}: position error {1000 * e['position_m']:.2f} mm, "
              f"orientation error {e['orientation_rad']:.4f} rad")


def print_loop(run, s, wall_s):
    plant = s.get("plant", {})
    if "control_steps" in s:
        print(f"  loop: {s['control_steps']} steps ({s['sim_time_s']:.2f} s sim) in "
              f"{wall_s:.1f} s wall = {s['steps_per_wall_s']:.0f} steps/s")
    if "compute_time_s" in s:
        c = s["compute_time_s"]
        print(f"  controller compute time: median {1e3 * c['median']:.3f} ms, "
              f"p99 {1e3 * c['p99']:.3f} ms, max {1e3 * c['max']:.3f} ms")
    if "round_trip_median_s" in plant:
        print(f"  plant->service->plant round trip: median "
              f"{1e3 * plant['round_trip_median_s']:.3f} ms, p99 "
              f"{1e3 * plant['round_trip_p99_s']:.3f} ms; plant step median "
              f"{1e3 * plant.get('step_cpu_median_s', math.nan):.3f} ms")
    for topic, r in s.get("record", {}).items():
        print(f"  recorded {topic}: {r['received']} of {r['expected']} samples "
              f"({r['missing']} missing)")
    codes = getattr(run, "exit_codes", {})
    if codes:
        s_codes = ", ".join(f"{n} {c if isinstance(c, str) or c >= 0 else signal.Signals(-c).name}"
                            for n, c in codes.items())
        clean = all(c == 0 for c in codes.values())
        print(f"  processes stopped {'cleanly' if clean else 'NOT cleanly'}: {s_codes}")


def print_result(run, ok):
    required = [g for g in run.goal_results if g["required"]]
    if ok:
        print("  result: OK, all goals reached" if required and len(required) ==
              len(run.goal_results) else
              "  result: OK, all required goals reached" if required else "  result: OK")
    else:
        print("  result: FAILED" + ("" if all(g["reached"] for g in required)
                                   else ", NOT all goals reached")
              + ("" if all(c["ok"] for c in run.checks) else ", checks failed"))


def evaluate(run, rec):
    """Runs the scenario's evaluation (its checks go to run.checks)."""
    evaluation = EVALUATIONS.get(run.scenario)
    if evaluation and rec["state"].get("step"):
        evaluation(run, rec)


def summarize(run, wall_s, plots, error, rec=None):
    """Prints the summary and writes summary.json. Returns True if the scenario ran to its end,
    every required goal was reached and every check is within its limit."""
    rec = rec or load(run.out_dir, run.args.dt)
    s = collect(run, wall_s, plots, rec)
    s["checks"] = run.checks
    ok = error is None and all(g["reached"] for g in run.goal_results if g["required"]) and \
        all(c["ok"] for c in run.checks)
    s["error"] = error
    s["exit_codes"] = getattr(run, "exit_codes", {})
    print(f"\n==== summary: {run.scenario} ====")
    print_goals_and_checks(run, s)
    print_loop(run, s, wall_s)
    print(f"  plots and data in {run.out_dir}")
    for p in plots:
        print(f"    {p}")
    with open(os.path.join(run.out_dir, "summary.json"), "w") as f:
        json.dump(s, f, indent=2, default=str)
    if error:
        print(f"  error: {error}")
    print_result(run, ok)
    return ok
