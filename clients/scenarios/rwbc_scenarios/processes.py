"""The processes of a scenario: rwbc-plant, rwbc-service, rwbc-record (and rwbc-echo watchers)
started on one DDS domain with the loopback profile, the command-line clients run against them,
and every one of them stopped at the end (SIGINT, then SIGKILL, then rwbc-shm-clean)."""

import json
import math
import os
import re
import shlex
import signal
import subprocess
import time

from . import CONFIG_DIR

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

    def __init__(self, args, scenario, out_dir, log, robot, data=None, service_overrides=None,
                 plant_overrides=None, watch=(), file_edits=None):
        self.args = args
        self.scenario = scenario
        # The robot package (robot.RobotPackage) whose files the processes run with, and the
        # scenario's robot data from it (scenarios.setup).
        self.robot = robot
        self.data = data or {}
        # service.yaml / plant.yaml keys the scenario changes (each process runs with a copy in
        # the output folder) and the topics rwbc-echo writes to <out_dir>/<file> as JSON lines.
        self.service_overrides = service_overrides or {}
        self.plant_overrides = plant_overrides or {}
        # service.yaml's files (urdf, model, collision, controller) the scenario edits: {key:
        # function(text) -> text}; the service reads an edited copy in the output folder.
        self.file_edits = file_edits or {}
        self.watch = dict(watch)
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
        self.events = []  # pushes and marks: drawn as vertical lines in the plots
        self.windows = []  # scenario-specific stretches of plant time (evaluate.py reads them)
        os.makedirs(out_dir, exist_ok=True)

    def exe(self, name):
        path = os.path.join(self.bin, name)
        if not os.access(path, os.X_OK):
            raise ScenarioError(f"{path} not found: build it first (cmake --build ...)")
        return path

    def connection(self):
        return ["--domain", str(self.args.domain)]

    def start(self, name, argv, log_path=None):
        p = Process(name, argv, log_path or os.path.join(self.out_dir, name + ".log"), self.env)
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
        # Every file named on the command line: the binaries' defaults are the configuration of
        # the source tree they were built from, which need not be this one's.
        plant_args = [self.exe("rwbc-plant"), *self.connection(), "--lockstep",
                      "--stats-file", os.path.join(self.out_dir, "plant_stats.txt"),
                      "--urdf", self.robot.files["urdf"],
                      "--model", self.robot.files["model"], *self.plant_config_args()]
        self.start("rwbc-plant", plant_args)
        for topic, file_name in self.watch.items():
            # rwbc-echo prints one JSON object a line: the samples the recorder does not write
            # (contacts, collision pairs, demanded steering rates).
            self.start(f"rwbc-echo {topic}", [self.exe("rwbc-echo"), topic, *self.connection(),
                                               "--timeout", str(self.args.startup_timeout + 30)],
                       log_path=os.path.join(self.out_dir, file_name))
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
        """["--config", copy] with the scenario's service.yaml overrides applied, or the robot
        package's service.yaml if none."""
        overrides = self.service_overrides
        source = self.robot.service_yaml
        if not overrides and not self.file_edits:
            return ["--config", source]
        with open(source) as f:
            lines = f.read().splitlines()
        done = set()
        for i, line in enumerate(lines):
            key, sep, _ = line.partition(":")
            name = key.strip()
            if not sep:
                continue
            if not key.startswith(" ") and name in ("urdf", "model", "collision", "controller"):
                # The copy lives elsewhere: its paths must not be relative to it.
                value = self.robot.files[name]
                if name in self.file_edits:
                    with open(value) as f:
                        text = self.file_edits[name](f.read())
                    value = os.path.join(self.out_dir, os.path.basename(value))
                    with open(value, "w") as f:
                        f.write(text)
                    self.log(f"rwbc-service reads an edited {name} file: {value}")
                lines[i] = f"{name}: {value}"
            elif name in overrides:
                lines[i] = f"{key}: {overrides[name]}  # {self.scenario} (run_scenario.py)"
                done.add(name)
        return self.write_config("rwbc-service", source, lines, overrides, done)

    def plant_config_args(self):
        """["--config", copy] with the scenario's plant.yaml overrides applied, or the robot
        package's plant.yaml if none."""
        overrides = self.plant_overrides
        source = self.robot.plant_yaml
        if not overrides:
            return ["--config", source]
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
        return self.write_config("rwbc-plant", source, out, overrides, done)

    def write_config(self, process, source, lines, overrides, done):
        """Writes the edited copy of source to the output folder; ["--config", copy]."""
        missing = set(overrides) - done
        if missing:
            raise ScenarioError(f"{source}: no key {', '.join(sorted(missing))} to override")
        path = os.path.join(self.out_dir, os.path.basename(source))
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        self.log(f"{process} runs with {path}: "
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

    def ground_truth(self):
        _, out = self.client("rwbc-echo", "plant/ground_truth", "--count", "1",
                             *self.connection(), "--timeout", "20")
        return json.loads(out.splitlines()[-1])

    def sim_time(self):
        return self.ground_truth()["sim_time_s"]

    def tcp_pose(self, tcp):
        """The current actual pose (world) of the TCP named `tcp` (as rwbc/state names it)."""
        for t in self.state()["tcps"]:
            if t["name"] == tcp:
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
        return self.send_goal(label, argv, duration_s, must_succeed, wait)

    def posture_goal(self, label, duration_s, base=None, joints=None, interp="cubic",
                     must_succeed=True, wait="succeeded", torso=None):
        """Sends a posture goal (base pose x y theta in the odometry frame, joint positions
        {name: rad}, torso frame (position, quaternion)) with rwbc-goal and waits for it, as
        tcp_goal."""
        argv = ["posture", "--duration", str(duration_s), "--interp", interp, "--json", "--wait",
                wait, "--timeout", str(self.args.goal_timeout), *self.connection()]
        if base is not None:
            argv += ["--base", *map(str, base)]
        if torso is not None:
            argv += ["--torso-position", *map(str, torso[0]), "--torso-quaternion",
                     *map(str, torso[1])]
        for name, value in (joints or {}).items():
            argv += ["--joint", f"{name}={value}"]
        what = [f"base [{', '.join(f'{v:.3f}' for v in base)}]"] if base is not None else []
        what += [f"{len(joints)} joints"] if joints else []
        self.log(f"goal '{label}': posture {', '.join(what)} ({interp}, {duration_s} s)")
        return self.send_goal(label, argv, duration_s, must_succeed, wait)

    def send_goal(self, label, argv, duration_s, must_succeed, wait):
        """Runs rwbc-goal `argv` (once more after a service fault). Returns the goal's result
        (also in self.goal_results); raises if a required goal was not reached."""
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
        # The service's wall-clock stamp of its answer: diagnostics.csv maps it to plant time.
        accepted = next((s for s in statuses if s.get("status") == "ACCEPTED"), {})
        result = {"label": label, "exit_code": code, "reached": code == 0,
                  "accepted_stamp_ns": accepted.get("header", {}).get("stamp_ns", 0),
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

    def push(self, label, at_sim_time, force, duration_s, link, point=None):
        """rwbc-push: `force` (N, world) on URDF link `link` (at `point` of its frame, else its
        origin) from plant time at_sim_time for duration_s."""
        self.log(f"push '{label}': {force} N on {link} at sim t = {at_sim_time:.2f} s "
                 f"for {duration_s} s")
        extra = ["--point", *map(str, point)] if point is not None else []
        _, out = self.client("rwbc-push", "--link", link, "--force", *map(str, force), *extra,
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
        self.mark(f"push {label}", applied)

    def mark(self, label, sim_time_s):
        """An event of the scenario at plant time sim_time_s: a vertical line in the plots."""
        self.events.append({"label": label, "sim_time_s": sim_time_s})
        with open(os.path.join(self.out_dir, "events.json"), "w") as f:
            json.dump(self.events, f)

    def window(self, label, **data):
        """Records a stretch of the scenario (its label, plant times and set-up) for evaluate.py
        and the plots; saved to windows.json so that --plot-only finds it."""
        self.windows.append({"label": label, **data})
        with open(os.path.join(self.out_dir, "windows.json"), "w") as f:
            json.dump(self.windows, f, indent=1)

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


