#!/usr/bin/env python3
"""Re-run the paper's experiments through the real rwbc processes and plot them.

Starts rwbc-plant (lock-step) and rwbc-service on one DDS domain with the loopback profile, drives
them with the command-line clients (rwbc-cmd, rwbc-goal, rwbc-push), records rwbc/state,
rwbc/diagnostics and the plant's ground truth with rwbc-record, draws PNG plots (TCP error over
time, per-task torque norms, base motion) and prints a summary. Every process it starts is
stopped at the end: SIGINT, then SIGKILL after a timeout, then, if one was killed or crashed,
`rwbc-shm-clean` (its data-sharing segments, `fastdds shm clean` and the domain's orphaned ports).

Scenarios (Dietrich et al. 2012):
  reach-and-return  right TCP 0.25 m forward and 0.15 m up, then back to the start pose (the demo)
  fig14             right TCP set-point step of 0.2 m forward (x, streamed), the impedance's step
                    response
  fig16             right TCP 1 m forward and back on cubic trajectories (the base has to move),
                    the left TCP impedance released (live gains); checked like the paper's
                    Fig. 16: tracking error bounded, back at the start pose, the upper body in
                    another configuration (null-space reconfiguration)
  fig17             hold, pushes on the right TCP at t = 1 s and 5 s (rwbc-push)
  fig7              self-collision avoidance in gravity-compensation mode: the left forearm
                    pushed onto the right one (rwbc-push) for self_collision.damping_ratio 0, 0.7
                    and 1.3 (rwbc-gains); hull distances > 0, no plant contact, the damped
                    rebound slower and the repulsion lower
  fig11-13          a base pose goal whose ICR sweeps past the front wheels at 5.7 cm: ICR
                    avoidance off, on, and on with leg repulsion (rwbc-gains icr.*, legs.*);
                    steering-rate peaks, ICR and path deviation, leg extensions
  fig18             the right TCP reaches over a table while the base approaches it (the
                    closed-loop test's table, start posture and goals);
                    obstacle distance > 0, no plant contact, TCP at the object, base held back

The robot is a robot package folder (--robot, default config/robots/justin): the processes run
with its files, and the scenarios take the robot's data from it (no robot facts in this code): its
model.yaml and URDF (TCP and torso frames, wheel modules) and its scenarios.yaml (start poses, the
links pushed and watched). A scenario whose data the package lacks stops before anything starts,
with the file and the key.

The code is in rwbc_scenarios/ (processes.py: bring-up, clients, recording, stop; robot.py: the
robot package; scenarios.py: the scenario scripts; evaluate.py: figures and checks; plot.py:
plots; report.py: the summary). Python standard library plus Debian's python3-yaml and
python3-matplotlib only.
"""

import argparse
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from rwbc_scenarios import CONFIG_DIR, SOURCE_DIR, plot  # noqa: E402
from rwbc_scenarios.evaluate import load  # noqa: E402
from rwbc_scenarios.processes import Log, Run, ScenarioError  # noqa: E402
from rwbc_scenarios.report import evaluate, summarize  # noqa: E402
from rwbc_scenarios.robot import RobotPackage  # noqa: E402
from rwbc_scenarios.scenarios import SCENARIO_FUNCTIONS, SCENARIOS, setup  # noqa: E402

DEFAULT_ROBOT = os.path.join(CONFIG_DIR, "robots", "justin")


def run_one(args, scenario, log, robot, config):
    out_dir = os.path.join(args.out, scenario)
    run = Run(args, scenario, out_dir, log, robot, data=config["data"],
              service_overrides=config.get("service"), plant_overrides=config.get("plant"),
              watch=config.get("watch", {}), file_edits=config.get("files"))
    log(f"==== scenario {scenario}: domain {args.domain}, output {out_dir}")
    t0 = time.monotonic()
    error = None
    try:
        run.bring_up()
        SCENARIO_FUNCTIONS[scenario](run)
    except ScenarioError as e:
        error = str(e)
        log(f"scenario {scenario} failed: {error}")
    except KeyboardInterrupt:
        error = "interrupted"
        log("interrupted")
    finally:
        run.stop_all()
    wall_s = time.monotonic() - t0
    rec = load(out_dir, args.dt)
    try:
        evaluate(run, rec)
    except (KeyError, ValueError, IndexError, ZeroDivisionError, StopIteration) as e:
        # A scenario cut short leaves recordings its evaluation cannot read.
        run.check(f"{scenario} evaluation", type(e).__name__, "runs", False, note=str(e))
    plots = plot.plot(run, rec, args.dt, os.path.abspath(__file__), args.dpi)
    return summarize(run, wall_s, plots, error, rec)


class PlotRun:
    """What the plots of a finished scenario folder need of a Run (--plot-only)."""

    def __init__(self, out_dir, args, robot):
        self.out_dir = out_dir
        self.scenario = os.path.basename(out_dir)
        self.args = args
        self.robot = robot
        self.data = setup(self.scenario, robot)["data"] if self.scenario in SCENARIOS else {}
        self.checks, self.goal_results, self.events, self.windows = [], [], [], []

    def log(self, message):
        print(message, file=sys.stderr)

    def check(self, *_, **__):
        pass


def plot_only(out_dir, args):
    run = PlotRun(out_dir, args, RobotPackage(args.robot))
    rec = load(out_dir, args.dt)
    run.windows, run.events = rec["windows"], rec["events"]
    if run.scenario in plot.SCENARIO_PLOTS and rec["state"].get("step"):
        evaluate(run, rec)  # the scenario's own figure is drawn from its evaluation
    return plot.plot(run, rec, args.dt, os.path.abspath(__file__), args.dpi)


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenarios", nargs="*", default=["reach-and-return"],
                        help=f"any of {', '.join(SCENARIOS)}, or all (default reach-and-return)")
    parser.add_argument("--build-dir", default=os.path.join(SOURCE_DIR, "build", "release"),
                        help="CMake build folder holding bin/ (default build/release)")
    parser.add_argument("--out", default=None,
                        help="output folder (default <build-dir>/scenarios/<date-time>)")
    parser.add_argument("--domain", type=int, default=100 + os.getpid() % 100,
                        help="DDS domain id (default 100 + pid %% 100)")
    parser.add_argument("--robot", default=DEFAULT_ROBOT, metavar="DIR",
                        help="robot package folder: service.yaml (naming the URDF, model.yaml, "
                             "collision.yaml, controller.yaml), plant.yaml and the scenarios' "
                             "robot data scenarios.yaml (default config/robots/justin)")
    parser.add_argument("--profile", default=os.path.join(CONFIG_DIR, "dds", "loopback.xml"),
                        help="Fast DDS profile file (default config/dds/loopback.xml)")
    parser.add_argument("--service-args", default="--watchdog-ms 2000",
                        help="extra arguments for rwbc-service (one string; default "
                             "'--watchdog-ms 2000': these shared hosts stall for tens of ms, and "
                             "in lock-step a stall costs time, not accuracy)")
    parser.add_argument("--dt", type=float, default=0.001, help="plant time step, s")
    parser.add_argument("--startup-timeout", type=float, default=60.0)
    parser.add_argument("--goal-timeout", type=float, default=30.0,
                        help="seconds beyond a goal's duration to wait for SUCCEEDED")
    parser.add_argument("--stop-timeout", type=float, default=10.0,
                        help="seconds between SIGINT and SIGKILL")
    parser.add_argument("--keep-going", action="store_true",
                        help="continue a scenario after a goal that was not reached")
    parser.add_argument("--plot-only", metavar="DIR",
                        help="only draw the plots of a finished scenario folder")
    parser.add_argument("--dpi", type=int, default=plot.DPI,
                        help=f"resolution of the PNG plots (default {plot.DPI})")
    args = parser.parse_args()

    if args.plot_only:
        try:
            paths = plot_only(os.path.abspath(args.plot_only), args)
        except ScenarioError as e:
            print(f"run_scenario.py: {e}", file=sys.stderr)
            return 2
        for path in paths:
            print(path)
        return 0

    names = list(SCENARIOS) if "all" in args.scenarios else args.scenarios
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        parser.error(f"unknown scenario(s) {', '.join(unknown)}; choose from {', '.join(SCENARIOS)}")
    if not 0 <= args.domain <= 232:
        parser.error("--domain must be 0..232")
    args.build_dir = os.path.abspath(args.build_dir)
    if args.out is None:
        args.out = os.path.join(args.build_dir, "scenarios", time.strftime("%Y%m%d-%H%M%S"))
    args.out = os.path.abspath(args.out)

    # The robot package and every scenario's data from it, before anything starts.
    try:
        robot = RobotPackage(args.robot)
        configs = {n: setup(n, robot) for n in names}
    except ScenarioError as e:
        print(f"run_scenario.py: {e}", file=sys.stderr)
        return 2

    log = Log()
    # SIGTERM ends the run like SIGINT: the processes are still stopped cleanly.
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    results = {n: run_one(args, n, log, robot, configs[n]) for n in names}
    print("\n==== scenarios: " + ", ".join(f"{n} {'OK' if ok else 'FAILED'}"
                                          for n, ok in results.items()))
    print(f"output folder: {args.out}")
    return 0 if all(results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
