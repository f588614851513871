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

Python standard library plus Debian's python3-matplotlib only.
"""

import argparse
import csv
import json
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.path.normpath(os.path.join(HERE, "..", ".."))
CONFIG_DIR = os.path.join(SOURCE_DIR, "config")
SCENARIOS = ("reach-and-return", "fig14", "fig16", "fig17")
# service.yaml keys a scenario changes (the service runs with a copy in the output folder).
# fig16: the target 1 m ahead of the right TCP (which starts 1.92 m high) is 2.67 m from
# base_link, beyond goals.max_distance_m = 2.5 -- a sanity bound on a goal's distance from the
# base when it is sent, while in this experiment the base drives towards the goal.
SERVICE_OVERRIDES = {"fig16": {"max_distance_m": 3.0}}
# plant.yaml top-level keys a scenario replaces (the plant runs with a copy in the output folder).
# fig16: the paper's experiment is in free space; plant.yaml's world holds the table of Fig. 18
# at x = 1.30..2.10 m, right where the base drives and the right TCP reaches (the service sees it
# through the simulated ToF: its obstacle task pushed the robot back with up to 100 N m, the
# right TCP ended 0.14 m short and stuck 0.12 m off its start pose on the way back).
PLANT_OVERRIDES = {"fig16": {"world_objects": "[]"}}


class ScenarioError(RuntimeError):
    """A step of a scenario failed; the message says which and why."""


class Log:
    """Progress lines with the time since the start of the run."""

    def __init__(self):
        self.start = time.monotonic()

    def __call__(self, message):
        print(f"[{time.monotonic() - self.start:7.1f} s] {message}", flush=True)


class Process:
    """A started child with its output in a log file; stopped with SIGINT, then SIGKILL."""

    def __init__(self, name, argv, log_path, env):
        self.name = name
        self.argv = argv
        self.log_path = log_path
        self._log = open(log_path, "wb")
        self.proc = subprocess.Popen(argv, stdout=self._log, stderr=subprocess.STDOUT, env=env,
                                     start_new_session=True)
        self.killed = False

    def running(self):
        return self.proc.poll() is None

    def stop(self, timeout_s):
        """SIGINT, wait up to timeout_s, then SIGKILL. Returns the exit code."""
        if self.running():
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.killed = True
                self.proc.kill()
                self.proc.wait(timeout=10)
        self._log.close()
        return self.proc.returncode

    def tail(self, lines=15):
        try:
            with open(self.log_path, "r", errors="replace") as f:
                return "".join(f.readlines()[-lines:])
        except OSError:
            return ""


class Run:
    """One scenario: the processes, the clients and the output folder."""

    def __init__(self, args, scenario, out_dir, log):
        self.args = args
        self.scenario = scenario
        self.out_dir = out_dir
        self.log = log
        self.bin = os.path.join(args.build_dir, "bin")
        self.env = dict(os.environ)
        self.env["FASTRTPS_DEFAULT_PROFILES_FILE"] = args.profile
        self.env.setdefault("CYCLONEDDS_URI",
                            "file://" + os.path.join(CONFIG_DIR, "dds", "cyclone-loopback.xml"))
        self.processes = []
        self.goal_results = []
        self.checks = []  # scenario-specific figures with a pass limit (see check())
        self.events = []  # pushes: drawn as vertical lines in the plots
        os.makedirs(out_dir, exist_ok=True)

    def exe(self, name):
        path = os.path.join(self.bin, name)
        if not os.access(path, os.X_OK):
            raise ScenarioError(f"{path} not found: build it first (cmake --build ...)")
        return path

    def connection(self):
        return ["--domain", str(self.args.domain)]

    def start(self, name, argv):
        p = Process(name, argv, os.path.join(self.out_dir, name + ".log"), self.env)
        self.processes.append(p)
        self.log(f"started {name} (pid {p.proc.pid}): {' '.join(argv[1:])}")
        return p

    def client(self, name, *argv, timeout_s=60.0, check=True):
        """Runs a client to its end. Returns (exit code, stdout)."""
        cmd = [self.exe(name), *argv]
        try:
            r = subprocess.run(cmd, env=self.env, capture_output=True, text=True,
                               timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise ScenarioError(f"{name} did not finish within {timeout_s:.0f} s")
        with open(os.path.join(self.out_dir, "clients.log"), "a") as f:
            f.write(f"$ {' '.join(shlex.quote(c) for c in cmd)}\n{r.stdout}{r.stderr}"
                    f"(exit {r.returncode})\n")
        if check and r.returncode != 0:
            raise ScenarioError(f"{name} {' '.join(argv)} failed (exit {r.returncode}): "
                                f"{r.stderr.strip() or r.stdout.strip()}")
        return r.returncode, r.stdout

    def check_alive(self):
        for p in self.processes:
            if p.name in ("rwbc-plant", "rwbc-service") and not p.running():
                raise ScenarioError(f"{p.name} exited (code {p.proc.returncode}):\n{p.tail()}")

    # ---- the pieces a scenario is built from -------------------------------------------------

    def bring_up(self):
        plant_args = [self.exe("rwbc-plant"), *self.connection(), "--lockstep",
                      "--stats-file", os.path.join(self.out_dir, "plant_stats.txt"),
                      *self.plant_config_args()]
        self.start("rwbc-plant", plant_args)
        # The recorder starts before the service, so it has discovered everything by the time
        # the service activates (the plant brakes, and the arms sag, until ACTIVATE).
        self.recorder = self.start("rwbc-record", [
            self.exe("rwbc-record"), *self.connection(), "--out-dir", self.out_dir,
            "--ground-truth", "--summary", os.path.join(self.out_dir, "record_summary.json"),
            "--timeout", str(self.args.startup_timeout + 30)])
        service_args = [self.exe("rwbc-service"), *self.connection(),
                        *self.service_config_args(), *shlex.split(self.args.service_args)]
        self.start("rwbc-service", service_args)
        deadline = time.monotonic() + self.args.startup_timeout
        while True:
            self.check_alive()
            code, out = self.client("rwbc-cmd", "status", "--json", *self.connection(),
                                    "--timeout", "2", check=False)
            if code == 0:
                status = json.loads(out.splitlines()[-1])
                self.log(f"service up: mode {status['mode']}, plant link "
                         f"{'ok' if status['plant_link_ok'] else 'down'}")
                if status["plant_link_ok"]:
                    break
            if time.monotonic() > deadline:
                raise ScenarioError(f"rwbc-service not ready within {self.args.startup_timeout} s")
        self.command("activate")
        # The recorder joined before the service: its first state sample is written soon.
        self.wait_for_file(os.path.join(self.out_dir, "state.csv"), min_lines=2)

    def service_config_args(self):
        """["--config", copy] with the scenario's SERVICE_OVERRIDES applied, or [] if none."""
        overrides = SERVICE_OVERRIDES.get(self.scenario)
        if not overrides:
            return []
        source = os.path.join(CONFIG_DIR, "robots", "justin", "service.yaml")
        with open(source) as f:
            lines = f.read().splitlines()
        folder = os.path.dirname(source)
        done = set()
        for i, line in enumerate(lines):
            key, sep, rest = line.partition(":")
            name = key.strip()
            if not sep:
                continue
            if not key.startswith(" ") and name in ("urdf", "model", "collision", "controller"):
                # The copy lives elsewhere: its paths must not be relative to it.
                value = rest.split("#")[0].strip()
                lines[i] = f"{name}: {os.path.join(folder, value)}"
            elif name in overrides:
                lines[i] = f"{key}: {overrides[name]}  # {self.scenario} (run_scenario.py)"
                done.add(name)
        missing = set(overrides) - done
        if missing:
            raise ScenarioError(f"{source}: no key {', '.join(sorted(missing))} to override")
        path = os.path.join(self.out_dir, "service.yaml")
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        self.log(f"rwbc-service runs with {path}: "
                 + ", ".join(f"{k} = {v}" for k, v in overrides.items()))
        return ["--config", path]

    def plant_config_args(self):
        """["--config", copy] with the scenario's PLANT_OVERRIDES applied, or [] if none."""
        overrides = PLANT_OVERRIDES.get(self.scenario)
        if not overrides:
            return []
        source = os.path.join(CONFIG_DIR, "robots", "justin", "plant.yaml")
        with open(source) as f:
            lines = f.read().splitlines()
        out, skipping, done = [], False, set()
        for line in lines:
            name = line.split(":")[0]
            if skipping and (line.startswith(" ") or not line.strip()):
                continue  # the replaced key's block
            skipping = False
            if not line.startswith((" ", "#")) and name in overrides:
                out.append(f"{name}: {overrides[name]}  # {self.scenario} (run_scenario.py)")
                done.add(name)
                skipping = True
                continue
            out.append(line)
        missing = set(overrides) - done
        if missing:
            raise ScenarioError(f"{source}: no key {', '.join(sorted(missing))} to override")
        path = os.path.join(self.out_dir, "plant.yaml")
        with open(path, "w") as f:
            f.write("\n".join(out) + "\n")
        self.log(f"rwbc-plant runs with {path}: "
                 + ", ".join(f"{k} = {v}" for k, v in overrides.items()))
        return ["--config", path]

    def check(self, name, value, limit, ok, unit="", note=""):
        """Records a figure of the scenario and whether it is within its limit."""
        self.checks.append({"name": name, "value": value, "limit": limit, "ok": bool(ok),
                            "unit": unit, "note": note})

    def wait_for_file(self, path, min_lines, timeout_s=30.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.check_alive()
            try:
                with open(path) as f:
                    if sum(1 for _ in f) >= min_lines:
                        return
            except OSError:
                pass
            time.sleep(0.1)
        raise ScenarioError(f"{path}: fewer than {min_lines} lines after {timeout_s:.0f} s")

    def command(self, name, *extra):
        _, out = self.client("rwbc-cmd", name, *extra, *self.connection(), "--timeout", "20")
        self.log(f"rwbc-cmd {name}: {out.strip()}")

    def gains(self, *assignments, ramp_s=0.5):
        """One atomic live gain update (rwbc-gains set), waited for."""
        _, out = self.client("rwbc-gains", "set", *assignments, "--ramp", str(ramp_s),
                             *self.connection(), "--timeout", "20")
        self.log(f"rwbc-gains set {' '.join(assignments)} (ramp {ramp_s} s): accepted")

    def state(self):
        _, out = self.client("rwbc-echo", "state", "--count", "1", *self.connection(),
                             "--timeout", "20")
        return json.loads(out.splitlines()[-1])

    def sim_time(self):
        _, out = self.client("rwbc-echo", "plant/ground_truth", "--count", "1",
                             *self.connection(), "--timeout", "20")
        return json.loads(out.splitlines()[-1])["sim_time_s"]

    def tcp_pose(self, tcp):
        """The current actual pose (world) of the TCP whose name starts with `tcp`."""
        for t in self.state()["tcps"]:
            if t["name"].startswith(tcp):
                return t["actual_pose"]
        raise ScenarioError(f"no TCP '{tcp}' in rwbc/state")

    def tcp_goal(self, label, position, relative, duration_s, interp="cubic", orientation=None,
                 tcp="right", must_succeed=True, wait="succeeded"):
        """Sends a TCP goal with rwbc-goal and waits for it (--wait `wait`: succeeded, or accepted
        to go on while it runs). Returns the goal's result (also in self.goal_results)."""
        if relative:
            # Resolve the offset here, once: a retry after a fault must aim at the same target.
            pose = self.tcp_pose(tcp)
            p, q = pose["position_m"], pose["orientation"]
            position = [p["x"] + position[0], p["y"] + position[1], p["z"] + position[2]]
            orientation = orientation or [q["x"], q["y"], q["z"], q["w"]]
            relative = False
        argv = ["tcp", "--tcp", tcp, "--position", *map(str, position), "--duration",
                str(duration_s), "--interp", interp, "--json", "--wait", wait, "--timeout",
                str(self.args.goal_timeout), *self.connection()]
        if relative:
            argv.append("--relative")
        if orientation is not None:
            argv += ["--quaternion", *map(str, orientation)]
        self.log(f"goal '{label}': {tcp} TCP to [{', '.join(f'{v:.3f}' for v in position)}] "
                 f"({interp}, {duration_s} s)")
        for attempt in (1, 2):
            code, out = self.client("rwbc-goal", *argv,
                                    timeout_s=duration_s + self.args.goal_timeout + 30,
                                    check=False)
            statuses = [json.loads(l) for l in out.splitlines() if l.startswith("{")]
            last = next((s for s in reversed(statuses) if "status" in s), None)
            if attempt == 1 and last and last["status"] == "ABORTED" and "FAULT" in last["reason"]:
                # A host stall tripped the service's watchdog: recover and send the goal again.
                self.log(f"goal '{label}' aborted by a service fault ({last['reason']}): "
                         "clear-fault, activate, retry")
                self.command("clear-fault")
                self.command("activate")
                continue
            break
        sent = next((s["sent"] for s in statuses if "sent" in s), {})
        result = {"label": label, "exit_code": code, "reached": code == 0,
                  "required": must_succeed, "goal_id": sent.get("goal_id", 0), "wait": wait,
                  "status": last["status"] if last else "NO ANSWER",
                  "reason": last["reason"] if last else "",
                  "position_error_m": last["position_error_m"] if last else math.nan,
                  "orientation_error_rad": last["orientation_error_rad"] if last else math.nan}
        self.goal_results.append(result)
        self.log(f"goal '{label}': {result['status']} position error "
                 f"{result['position_error_m']:.4f} m, orientation error "
                 f"{result['orientation_error_rad']:.4f} rad"
                 + (f" ({result['reason']})" if result["reason"] else ""))
        if must_succeed and code != 0 and not self.args.keep_going:
            raise ScenarioError(f"goal '{label}' not reached (exit {code})")
        return result

    def push(self, label, at_sim_time, force, duration_s, link="right_tcp"):
        self.log(f"push '{label}': {force} N on {link} at sim t = {at_sim_time:.2f} s "
                 f"for {duration_s} s")
        _, out = self.client("rwbc-push", "--link", link, "--force", *map(str, force),
                             "--duration", str(duration_s), "--at-time", str(at_sim_time),
                             *self.connection(), "--timeout", "60", timeout_s=300)
        # rwbc-push writes the push as soon as it has found the plant, and the plant holds it
        # until its sim time reaches at_sim_time; a client that found the plant only after that
        # time pushes on arrival, late. Draw it where it happened and say by how much it was late.
        m = re.search(r"starts at sim time ([0-9.eE+-]+) s", out)
        applied = float(m.group(1)) if m else at_sim_time
        late = applied - at_sim_time
        w = re.search(r"plant at ([0-9.eE+-]+) s when written", out)
        written = f"written at sim t = {float(w.group(1)):.2f} s; " if w else ""
        if late > 0.05:
            self.log(f"push '{label}' started at sim t = {applied:.3f} s, {late:.3f} s late")
        self.check(f"push '{label}' delay", late, "< 0.1", late < 0.1, "s",
                   f"{written}sim time at which it started, minus the one asked for")
        self.events.append({"label": f"push {label}", "sim_time_s": applied})
        with open(os.path.join(self.out_dir, "events.json"), "w") as f:
            json.dump(self.events, f)

    def wait_sim(self, seconds):
        """Lets the simulation run for `seconds` of plant time (lock-step may be slower)."""
        t_end = self.sim_time() + seconds
        deadline = time.monotonic() + 60 + 20 * seconds
        while self.sim_time() < t_end:
            self.check_alive()
            if time.monotonic() > deadline:
                raise ScenarioError(f"the plant did not advance {seconds} s of sim time")
            time.sleep(0.2)

    def stop_all(self):
        killed = False
        self.exit_codes = {}
        for p in reversed(self.processes):
            if p.running():
                self.log(f"stopping {p.name} (SIGINT)")
            code = p.stop(self.args.stop_timeout)
            # Killed here, or ended by a signal of its own (a crash): its shared memory stays.
            killed = killed or p.killed or (code is not None and code < 0)
            self.exit_codes[p.name] = "killed" if p.killed else code
            if p.killed:
                self.log(f"{p.name} ignored SIGINT for {self.args.stop_timeout} s: killed")
            elif code not in (0, None):
                self.log(f"{p.name} exited with code {code}")
        if killed:
            self.clean_shared_memory()

    def clean_shared_memory(self):
        """Removes what killed Fast DDS processes leave in /dev/shm: rwbc-shm-clean removes their
        data-sharing segments, runs `fastdds shm clean` (which removes only the transport's) and
        removes the ports of this run's domain that the killed ones kept from being removed
        (every process of the domain has stopped: --idle-domain)."""
        tool = os.path.join(self.bin, "rwbc-shm-clean")
        if os.access(tool, os.X_OK):
            r = subprocess.run([tool, "--quiet", "--idle-domain", str(self.args.domain)],
                               capture_output=True, text=True, env=self.env)
            if r.returncode == 0:
                self.log("cleaned the shared memory of killed processes (rwbc-shm-clean)")
            else:
                self.log(f"rwbc-shm-clean exited with {r.returncode}: {r.stderr.strip()}")
        else:
            subprocess.run(["fastdds", "shm", "clean"], capture_output=True, env=self.env)
            self.log("cleaned the shared-memory transport's files of killed processes (fastdds shm "
                     f"clean); {tool} is not built, so their data-sharing segments are left")


# ---- scenarios -------------------------------------------------------------------------------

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
    # SERVICE_OVERRIDES["fig16"]. The return starts 1 s (plant time) after the forward
    # trajectory ends, as a planned experiment would, not when the service gives the far goal up
    # (it would abort it 3 s after the end: the impedance has no integrator and the latched left
    # TCP and base posture hold the base back, so more than the 1 cm tolerance remains); the far
    # goal is then preempted by the return. evaluate_fig16 judges it as the paper's Fig. 16.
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


def evaluate_fig16(run, state):
    """The paper's Fig. 16 in figures, from state.csv: tracking error while the right TCP moves,
    base travel, and the null-space reconfiguration (the upper body ends in another
    configuration although the right TCP is back at its start pose). Limits as in
    tests/closed_loop/controller/test_paper_figures.cpp (Fig16OneMetreForwardAndBack)."""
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


def evaluate_fig14(run, state):
    """The paper's Fig. 14 in figures (issue 4, tests/closed_loop/controller/test_fig14_step.cpp):
    after the 0.2 m step the position error is within 1 cm of its final value by 0.5 s and stays
    there; overshoot and steady-state error are reported."""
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


def evaluate_fig17(run, state):
    """The paper's Fig. 17 in figures (issue 4, tests/closed_loop/controller/test_paper_figures.cpp
    Fig17PushesOnTheRightTcp): at the end of each push the right TCP is deflected within 20 % of
    F / K_t, and 2.5 s after the release it is back within 1 cm and 1 degree."""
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


EVALUATIONS = {"fig14": evaluate_fig14, "fig16": evaluate_fig16, "fig17": evaluate_fig17}


# label ("t = <s> s" after the scenario's t = 0), force (N, world), duration (s)
FIG17_PUSHES = (("t = 1 s", [0.0, 40.0, 0.0], 0.5), ("t = 5 s", [40.0, 0.0, -20.0], 0.5))


def scenario_fig17(run):
    # t = 0 well ahead in plant time: both rwbc-push clients start now, find the plant and write
    # their pushes, which the plant holds until their start times. The lock-step plant runs about
    # 2.6x faster than real time here, and the sim time read just before is already old when the
    # clients start: with t = 0 6 s ahead, a CI host under load (the container build beside it)
    # had the first push arrive 2.6 s after its start time. 20 s of plant time is ~8 s of wall
    # time for the clients to find the plant.
    t0 = run.sim_time() + 20.0
    errors = []

    def push(label, force, duration):
        try:
            run.push(label, t0 + float(label.split()[2]), force, duration)
        except ScenarioError as e:
            errors.append(e)

    pushes = [threading.Thread(target=push, args=p) for p in FIG17_PUSHES]
    for p in pushes:
        p.start()
    for p in pushes:
        p.join()
    if errors:
        raise errors[0]
    run.events.sort(key=lambda e: e["sim_time_s"])
    run.wait_sim(3.5)  # the last push's residual is read 2.5 s after its release


SCENARIO_FUNCTIONS = {
    "reach-and-return": scenario_reach_and_return,
    "fig14": scenario_fig14,
    "fig16": scenario_fig16,
    "fig17": scenario_fig17,
}


# ---- data and plots --------------------------------------------------------------------------

def read_csv(path):
    """Returns {column: [value]} (empty if the file is missing or has no rows): ints for the
    integers rwbc-record writes exactly (stamps, sequence numbers, steps, goal ids), else floats
    (nan for what does not parse)."""
    if not os.path.exists(path):
        return {}
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return {}
        cols = {h: [] for h in header}
        for row in reader:
            if len(row) != len(header):
                continue
            for h, v in zip(header, row):
                try:
                    cols[h].append(int(v) if v.isdigit() else float(v))
                except ValueError:
                    cols[h].append(math.nan)
    return cols


def percentile(values, p):
    v = sorted(x for x in values if not math.isnan(x))
    if not v:
        return math.nan
    return v[min(len(v) - 1, int(p * (len(v) - 1) + 0.5))]


def plot(run, dt_s):
    """Writes tcp_error.png, task_torques.png, base_motion.png. Returns the files written."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        # A python3 of its own (pyenv, venv) lacks Debian's python3-matplotlib: plot with the
        # system interpreter instead.
        system_python = "/usr/bin/python3"
        if os.path.realpath(sys.executable) != os.path.realpath(system_python) and \
                os.access(system_python, os.X_OK):
            r = subprocess.run([system_python, os.path.abspath(__file__), "--plot-only",
                                run.out_dir, "--dt", str(dt_s)], capture_output=True, text=True)
            if r.returncode == 0:
                return [l for l in r.stdout.splitlines() if l.endswith(".png")]
            run.log(f"plotting with {system_python} failed: {r.stderr.strip()}")
        run.log("python3-matplotlib missing: no plots (apt-get install python3-matplotlib)")
        return []
    written = []
    state = read_csv(os.path.join(run.out_dir, "state.csv"))
    diag = read_csv(os.path.join(run.out_dir, "diagnostics.csv"))
    truth = read_csv(os.path.join(run.out_dir, "ground_truth.csv"))

    # One time origin for every plot: the first recorded control step (plant time).
    firsts = [c["step"][0] for c in (state, diag) if c.get("step")]
    step0 = min(firsts) if firsts else 0.0

    def time_axis(cols):
        return [(s - step0) * dt_s for s in cols.get("step", [])]

    events = []
    try:
        with open(os.path.join(run.out_dir, "events.json")) as f:
            events = json.load(f)
    except (OSError, ValueError):
        pass

    # Goal starts: where a TCP's active goal id changes to a new one in rwbc/state.
    for col in sorted(c for c in state if c.endswith("_goal_id")):
        previous = 0.0
        for step, goal in zip(state["step"], state[col]):
            if goal != previous and goal != 0:
                events.append({"label": f"goal {col[:-len('_goal_id')]}",
                               "sim_time_s": step * dt_s})
            previous = goal

    def mark_events(ax, cols):
        for e in events:
            ax.axvline(e["sim_time_s"] - step0 * dt_s, color="grey", linestyle=":")
            ax.text(e["sim_time_s"] - step0 * dt_s, ax.get_ylim()[1], e["label"],
                    fontsize="small", va="top", ha="left", color="grey")

    title = f"rwbc {run.scenario}"
    if state:
        t = time_axis(state)
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
        for col in sorted(c for c in state if c.endswith("_pos_err")):
            ax1.plot(t, [1000 * v for v in state[col]], label=col[:-len("_pos_err")])
        for col in sorted(c for c in state if c.endswith("_rot_err")):
            ax2.plot(t, state[col], label=col[:-len("_rot_err")])
        ax1.set_ylabel("position error [mm]")
        ax2.set_ylabel("orientation error [rad]")
        ax2.set_xlabel("time [s]")
        ax1.legend()
        ax1.set_title(f"{title}: TCP error (desired - actual)")
        for ax in (ax1, ax2):
            ax.grid(True)
            mark_events(ax, state)
        written.append(save(fig, run.out_dir, "tcp_error.png", plt))

    if diag:
        t = time_axis(diag)
        fig, ax = plt.subplots(figsize=(9, 5))
        for col in sorted(c for c in diag if c.startswith("task_") and c.endswith("_torque_nm")):
            name = col[len("task_"):-len("_torque_nm")]
            ax.plot(t, diag[col], "--" if name == "gravity" else "-", label=name)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("|tau_task| [Nm]")
        ax.set_title(f"{title}: per-task torque norms")
        ax.grid(True)
        mark_events(ax, diag)
        ax.legend(fontsize="small", ncol=2)
        written.append(save(fig, run.out_dir, "task_torques.png", plt))

    if state or truth:
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
        if state:
            t = time_axis(state)
            ax1.plot(t, state["base_x"], label="x (odometry)")
            ax1.plot(t, state["base_y"], label="y (odometry)")
            ax1.plot(t, state["base_theta"], label="theta [rad] (odometry)")
            ax2.plot(state["base_x"], state["base_y"], label="odometry")
        if truth:
            tt = [v - step0 * dt_s for v in truth["t_s"]]
            ax1.plot(tt, truth["base_x"], "--", label="x (ground truth)")
            ax1.plot(tt, truth["base_y"], "--", label="y (ground truth)")
            ax2.plot(truth["base_x"], truth["base_y"], "--", label="ground truth")
        ax1.set_xlabel("time [s]")
        ax1.set_ylabel("[m], [rad]")
        ax1.set_title(f"{title}: base pose")
        ax1.grid(True)
        ax1.legend(fontsize="small")
        ax2.set_xlabel("x [m]")
        ax2.set_ylabel("y [m]")
        ax2.set_title("base path")
        ax2.axis("equal")
        ax2.grid(True)
        ax2.legend(fontsize="small")
        written.append(save(fig, run.out_dir, "base_motion.png", plt))
    return written


def save(fig, out_dir, name, plt):
    path = os.path.join(out_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def summarize(run, wall_s, plots, error):
    """Prints the summary and writes summary.json. Returns True if the scenario ran to its end
    and every goal was reached."""
    state = read_csv(os.path.join(run.out_dir, "state.csv"))
    diag = read_csv(os.path.join(run.out_dir, "diagnostics.csv"))
    record = {}
    try:
        with open(os.path.join(run.out_dir, "record_summary.json")) as f:
            record = json.load(f)
    except (OSError, ValueError):
        pass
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
    evaluate = EVALUATIONS.get(run.scenario)
    if evaluate and state.get("step"):
        evaluate(run, state)
    s["checks"] = run.checks
    ok = error is None and all(g["reached"] for g in run.goal_results if g["required"]) and \
        all(c["ok"] for c in run.checks)
    s["error"] = error
    s["exit_codes"] = getattr(run, "exit_codes", {})
    print(f"\n==== summary: {run.scenario} ====")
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
    print(f"  plots and data in {run.out_dir}")
    for p in plots:
        print(f"    {p}")
    with open(os.path.join(run.out_dir, "summary.json"), "w") as f:
        json.dump(s, f, indent=2, default=str)
    if error:
        print(f"  error: {error}")
    required = [g for g in run.goal_results if g["required"]]
    if ok:
        print("  result: OK, all goals reached" if required and len(required) ==
              len(run.goal_results) else
              "  result: OK, all required goals reached" if required else "  result: OK")
    else:
        print("  result: FAILED" + ("" if all(g["reached"] for g in required)
                                   else ", NOT all goals reached")
              + ("" if all(c["ok"] for c in run.checks) else ", checks failed"))
    return ok


def run_one(args, scenario, log):
    out_dir = os.path.join(args.out, scenario)
    run = Run(args, scenario, out_dir, log)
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
    plots = plot(run, args.dt)
    return summarize(run, wall_s, plots, error)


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
    args = parser.parse_args()

    if args.plot_only:
        class PlotRun:
            out_dir = os.path.abspath(args.plot_only)
            scenario = os.path.basename(out_dir)
            log = staticmethod(lambda m: print(m, file=sys.stderr))
        for path in plot(PlotRun(), args.dt):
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

    log = Log()
    # SIGTERM ends the run like SIGINT: the processes are still stopped cleanly.
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    results = {n: run_one(args, n, log) for n in names}
    print("\n==== scenarios: " + ", ".join(f"{n} {'OK' if ok else 'FAILED'}"
                                          for n, ok in results.items()))
    print(f"output folder: {args.out}")
    return 0 if all(results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
