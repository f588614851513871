#!/usr/bin/env python3
"""Integration tests of the rwbc command-line clients against the real processes.

One test per invocation: `client_tests.py TEST --bin BUILD/bin --config CONFIG_DIR --domain-offset N`.
Every child runs with the loopback profile on the test's own domain; every wait is bounded and
on a condition; every process started is stopped (SIGINT, then SIGKILL) and shared memory of a
killed one cleaned. Exit 0 = pass, 77 = skipped (ctest SKIP_RETURN_CODE), else fail.
"""

import argparse
import fcntl
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77
TOOLS = ["rwbc-goal", "rwbc-gains", "rwbc-cmd", "rwbc-echo", "rwbc-record", "rwbc-push",
         "rwbc-cyclone-goal"]


class Failure(Exception):
    pass


class Skip(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


class Env:
    def __init__(self, args, tmp):
        self.bin = args.bin
        self.config = args.config
        self.domain = args.domain
        self.tmp = tmp
        self.env = dict(os.environ)
        self.env["FASTRTPS_DEFAULT_PROFILES_FILE"] = os.path.join(args.config, "dds",
                                                                   "loopback.xml")
        self.env["CYCLONEDDS_URI"] = "file://" + os.path.join(args.config, "dds",
                                                              "cyclone-loopback.xml")
        self.children = []

    def exe(self, name):
        return os.path.join(self.bin, name)

    def run(self, name, *argv, timeout=60):
        r = subprocess.run([self.exe(name), *argv], env=self.env, capture_output=True, text=True,
                           timeout=timeout)
        print(f"$ {name} {' '.join(argv)}\n{r.stdout}{r.stderr}(exit {r.returncode})", flush=True)
        return r

    def start(self, name, *argv):
        log = open(os.path.join(self.tmp, f"{name}.{len(self.children)}.log"), "wb")
        p = subprocess.Popen([self.exe(name), *argv], env=self.env, stdout=log,
                             stderr=subprocess.STDOUT, start_new_session=True)
        self.children.append((name, p, log))
        return p

    def start_plant(self, lockstep=False):
        if not os.access(self.exe("rwbc-plant"), os.X_OK):
            raise Skip("rwbc-plant is not built")
        args = ["--domain", str(self.domain)]
        if lockstep:
            args.append("--lockstep")
        return self.start("rwbc-plant", *args)

    def start_service(self):
        if not os.access(self.exe("rwbc-service"), os.X_OK):
            raise Skip("rwbc-service is not built yet")
        self.start_plant(lockstep=True)
        # A generous watchdog: host stalls of tens of ms must not FAULT a test of the clients.
        self.start("rwbc-service", "--domain", str(self.domain), "--watchdog-ms", "2000")
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            r = self.run("rwbc-cmd", "status", "--json", *self.dom(), "--timeout", "2")
            if r.returncode == 0 and json.loads(r.stdout.splitlines()[-1])["plant_link_ok"]:
                break
        else:
            raise Failure("rwbc-service did not report a plant link within 60 s")
        r = self.run("rwbc-cmd", "activate", *self.dom(), "--timeout", "20")
        check(r.returncode == 0, "activate failed")

    def dom(self):
        return ["--domain", str(self.domain)]

    def stop_all(self):
        killed = False
        for name, p, log in reversed(self.children):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(timeout=10)
                    killed = True
            log.close()
            with open(log.name, errors="replace") as f:
                tail = f.readlines()[-8:]
            print(f"--- {name} (exit {p.returncode}) log tail:\n{''.join(tail)}", flush=True)
        if killed:
            # Data-sharing segments of the dead (fastdds shm clean leaves them), then ports; every
            # process of this test's domain has stopped.
            subprocess.run([os.path.join(self.bin, "rwbc-shm-clean"), "--quiet", "--idle-domain",
                            str(self.domain)], capture_output=True)


def truth_link(env, link, timeout="20"):
    r = env.run("rwbc-echo", "plant/ground_truth", "--count", "1", *env.dom(), "--timeout",
                timeout)
    check(r.returncode == 0, "no ground truth from the plant")
    sample = json.loads(r.stdout.splitlines()[-1])
    for l in sample["links"]:
        if l["name"] == link:
            p = l["pose"]["position_m"]
            return sample["sim_time_s"], (p["x"], p["y"], p["z"])
    raise Failure(f"{link} not in the ground truth links")


# ---- tests -----------------------------------------------------------------------------------

def test_help(env):
    for tool in TOOLS:
        r = env.run(tool, "--help", timeout=20)
        check(r.returncode == 0, f"{tool} --help exited {r.returncode}")
        check("usage" in r.stdout.lower() or "options" in r.stdout.lower(),
              f"{tool} --help printed no usage")


def test_bad_args(env):
    cases = [
        ("rwbc-goal", ["tcp", "--position", "1", "2"], "position"),
        ("rwbc-goal", ["tcp", "--position", "0", "0", "0", "--interp", "linear"], "interp"),
        ("rwbc-goal", ["tcp", "--position", "nan", "0", "0"], "finite"),
        ("rwbc-goal", ["posture", "--joint", "torso_joint_1"], "NAME=VALUE"),
        ("rwbc-goal", [], "subcommand"),
        ("rwbc-gains", ["set", "cartesian.right.stiffness_translational"], "NAME=VALUE"),
        ("rwbc-gains", ["set", "a=x"], "not a number"),
        ("rwbc-gains", ["set", "a=1,2"], "one value expected"),
        ("rwbc-cmd", ["fly"], "unknown command"),
        ("rwbc-cmd", ["enable-task"], "task"),
        ("rwbc-echo", ["no/such/topic"], "unknown topic"),
        ("rwbc-echo", ["state", "--domain", "999"], "domain"),
        ("rwbc-record", ["--count", "-3"], "count"),
        ("rwbc-record", ["--duration", "-1"], "-1: expected a number >= 0"),
        ("rwbc-goal", ["tcp", "--position", "0", "0", "0", "--timeout", "0"], "> 0"),
        ("rwbc-push", ["--force", "1", "0", "0"], "link"),
        ("rwbc-push", ["--link", "right_tcp", "--force", "inf", "0", "0"], "finite"),
        ("rwbc-cyclone-goal", ["--position", "1", "x", "0"], "position"),
        ("rwbc-cyclone-goal", ["--bogus"], "option"),
        ("rwbc-echo", ["state", "--namespace", "9bad"], "namespace"),
        ("rwbc-push", ["--link", "right_tcp"], "--force"),
        ("rwbc-goal", ["posture", "--torso-quaternion", "0", "0", "0", "1"], "--torso-position"),
        ("rwbc-cmd", [], "required"),
    ]
    for tool, argv, word in cases:
        r = env.run(tool, *argv, "--timeout", "1", timeout=30) if tool == "rwbc-echo" and \
            "--namespace" in argv else env.run(tool, *argv, timeout=30)
        check(r.returncode != 0, f"{tool} {argv}: exit 0 on bad arguments")
        # The Fast DDS clients' documented code for bad arguments (CLI11's own codes are mapped).
        check(tool == "rwbc-cyclone-goal" or r.returncode == 1,
              f"{tool} {argv}: exit {r.returncode} on bad arguments, expected 1")
        text = (r.stderr + r.stdout).lower()
        check(word.lower() in text, f"{tool} {argv}: the reason does not mention '{word}'")
        # Short numbers: no bound printed in full (CLI11's range checks print 1.797e308 so).
        check(len(max(re.findall(r"[0-9.]+", text), key=len, default="")) < 20,
              f"{tool} {argv}: a number printed in full: {text!r}")
    # Nobody on the domain: a client times out with a reason instead of hanging.
    r = env.run("rwbc-cmd", "activate", *env.dom(), "--timeout", "1", timeout=30)
    check(r.returncode == 4 and "not found" in r.stderr, "rwbc-cmd without a service: exit 4")
    r = env.run("rwbc-push", "--link", "right_tcp", "--force", "1", "0", "0", *env.dom(),
                "--timeout", "1", timeout=30)
    check(r.returncode == 4 and "no plant" in r.stderr, "rwbc-push without a plant: exit 4")


def test_push_moves_link(env):
    env.start_plant(lockstep=False)  # real time, braking: no commander needed
    # A scheduled push: written at once, held by the plant until its sim time reaches T.
    t0, p0 = truth_link(env, "right_tcp")
    start = t0 + 6.0
    push = subprocess.Popen([env.exe("rwbc-push"), "--link", "right_tcp", "--force", "0", "0",
                             "-300", "--duration", "0.2", "--at-time", f"{start:.3f}", *env.dom(),
                             "--timeout", "20"], env=env.env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    before = []  # (sim time, distance from p0) while the push waits
    while push.poll() is None:
        t, p = truth_link(env, "right_tcp")
        if t < start - 0.01:
            before.append((t, math.dist(p, p0)))
    out, err = push.communicate()
    check(push.returncode == 0, f"scheduled rwbc-push failed: {err.strip()}")
    m = re.search(r"starts at sim time ([0-9.]+) s \(plant at ([0-9.]+) s when written\)", out)
    check(m is not None, f"scheduled rwbc-push did not say when it starts: {out!r}")
    started, written = float(m.group(1)), float(m.group(2))
    print(f"scheduled push: written at sim t = {written:.3f} s, starts at {started:.3f} s "
          f"(asked {start:.3f} s); {len(before)} samples before it", flush=True)
    check(written < start and "late" not in out,
          f"the push was written at sim t = {written:.3f} s, after its start {start:.3f} s")
    check(abs(started - start) < 1e-3, f"it starts at {started:.3f} s, asked {start:.3f} s")
    check(before, "no ground-truth sample while the push waited")
    check(max(d for _, d in before) < 0.0005,
          f"right_tcp moved {1000 * max(d for _, d in before):.2f} mm before the push's start")
    deadline = time.monotonic() + 20
    moved = 0.0
    while time.monotonic() < deadline and moved < 0.005:
        _, p = truth_link(env, "right_tcp")
        moved = math.dist(p, p0)
    check(moved >= 0.005, f"right_tcp moved only {1000 * moved:.2f} mm after the scheduled push")

    # A link the plant does not have: refused by the client (the plant would drop it silently).
    r = env.run("rwbc-push", "--link", "no_such_link", "--force", "0", "0", "-300", *env.dom(),
                "--timeout", "20")
    check(r.returncode == 1 and "no such link" in r.stderr and "right_tcp" in r.stderr,
          "rwbc-push on an unknown link: exit 1 naming the plant's links")

    # An immediate push (no --at-time).
    t0, p0 = truth_link(env, "right_tcp")
    r = env.run("rwbc-push", "--link", "right_tcp", "--force", "0", "0", "-300",
                "--duration", "0.2", *env.dom(), "--timeout", "20")
    check(r.returncode == 0, "rwbc-push failed")
    deadline = time.monotonic() + 20
    moved = 0.0
    while time.monotonic() < deadline and moved < 0.005:
        _, p = truth_link(env, "right_tcp")
        moved = math.dist(p, p0)
    print(f"right_tcp moved {1000 * moved:.1f} mm under the push", flush=True)
    check(moved >= 0.005, f"right_tcp moved only {1000 * moved:.2f} mm")
    # A record of the ground truth passes its count check (best-effort, same host).
    r = env.run("rwbc-record", "--no-diagnostics", "--ground-truth", "--duration", "1",
                "--out-dir", env.tmp, *env.dom(), "--timeout", "10", timeout=60)
    check(r.returncode in (0, 4), "rwbc-record of the plant failed")


def test_cyclone_to_fastdds(env):
    """A TcpGoal written by the Cyclone C client arrives intact at a Fast DDS reader (rwbc-echo):
    discovery over UDP on loopback, matching QoS, identical type names and XCDR1 layout."""
    echo = subprocess.Popen([env.exe("rwbc-echo"), "goal/tcp", "--count", "1", *env.dom(),
                             "--timeout", "60"], env=env.env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        r = env.run("rwbc-cyclone-goal", "--send-only", "--tcp", "left", "--position", "0.1",
                    "0.2", "0.3", "--quaternion", "0", "0", "0.6", "0.8", "--duration", "2.5",
                    "--interp", "quintic", *env.dom(), "--timeout", "30", timeout=60)
        check(r.returncode == 0, "the Cyclone client could not deliver its goal")
        out, err = echo.communicate(timeout=30)
        print(out, err, flush=True)
        check(echo.returncode == 0, "rwbc-echo received no goal")
        g = json.loads(out.splitlines()[-1])
        p, q = g["target_pose"]["position_m"], g["target_pose"]["orientation"]
        check(g["tcp_name"] == "left" and g["reference_frame"] == "world", f"names {g}")
        check((p["x"], p["y"], p["z"]) == (0.1, 0.2, 0.3), f"position {p}")
        check((q["x"], q["y"], q["z"], q["w"]) == (0, 0, 0.6, 0.8), f"orientation {q}")
        check(g["duration_s"] == 2.5 and g["interpolation"] == "quintic", f"timing {g}")
        check(g["goal_id"] > 0, "goal id 0")
        # Without a service the full client times out with a reason (exit 4), it does not hang.
        r = env.run("rwbc-cyclone-goal", "--position", "0.1", "0.2", "0.3", *env.dom(),
                    "--timeout", "2", timeout=30)
        check(r.returncode == 4 and "not found" in r.stderr, "no service: exit 4 with a reason")
    finally:
        if echo.poll() is None:
            echo.kill()
            echo.wait()


def test_goal(env):
    env.start_service()
    r = env.run("rwbc-goal", "tcp", "--tcp", "right", "--position", "0.1", "0", "0.05",
                "--relative", "--duration", "1.5", "--json", *env.dom(), "--timeout", "60",
                timeout=180)
    check(r.returncode == 0, "the TCP goal was not reached")
    last = json.loads(r.stdout.splitlines()[-1])
    check(last["status"] == "SUCCEEDED", f"last status {last['status']}")
    # rwbc-goal writes an unanswered goal again (same id and stamp) and the service answers a
    # repeat instead of running it: one ACCEPTED, never preempted by itself.
    statuses = [s["status"] for s in map(json.loads, r.stdout.splitlines()) if "status" in s]
    check(statuses.count("ACCEPTED") == 1 and "PREEMPTED" not in statuses,
          f"goal statuses {statuses}")
    # The same --id in a later run is a new goal (a new stamp): it runs, and succeeds again.
    for offset in ("0.05", "-0.05"):
        r = env.run("rwbc-goal", "tcp", "--tcp", "right", "--position", "0", offset, "0",
                    "--relative", "--duration", "0.8", "--id", "4242", "--json", *env.dom(),
                    "--timeout", "60", timeout=180)
        check(r.returncode == 0, "a goal with a reused --id was not run")
        statuses = [s["status"] for s in map(json.loads, r.stdout.splitlines()) if "status" in s]
        check(statuses[0] == "ACCEPTED" and statuses[-1] == "SUCCEEDED",
              f"reused --id 4242: statuses {statuses}")
    # --wait none returns once the service has answered (delivery), without following the goal.
    r = env.run("rwbc-goal", "tcp", "--tcp", "right", "--position", "0", "0", "0.02",
                "--relative", "--duration", "0.5", "--wait", "none", "--json", *env.dom(),
                "--timeout", "30", timeout=120)
    check(r.returncode == 0, "--wait none failed")
    answers = [s for s in map(json.loads, r.stdout.splitlines()) if "status" in s]
    check(len(answers) == 1 and answers[0]["status"] == "ACCEPTED",
          f"--wait none: expected the one first answer ACCEPTED, got {answers}")
    r = env.run("rwbc-cmd", "hold", *env.dom(), "--timeout", "20")
    check(r.returncode == 0, "rwbc-cmd hold failed")
    r = env.run("rwbc-gains", "get", *env.dom())
    check(r.returncode == 0, "rwbc-gains get failed")
    listed = [line for line in r.stdout.splitlines() if line.startswith("  ")]
    check(len(listed) > 50, f"rwbc-gains get listed {len(listed)} parameters, not the table")
    # set prints what it changed, not the whole table.
    r = env.run("rwbc-gains", "set", "posture.stiffness=11", "nullspace_damping.gain=2.5",
                *env.dom())
    listed = [line.split() for line in r.stdout.splitlines() if line.startswith("  ")]
    check(r.returncode == 0 and sorted(listed) == [["nullspace_damping.gain", "2.5"],
                                           ["posture.stiffness", "11"]],
          f"rwbc-gains set printed {listed}, expected the two parameters it set")
    r = env.run("rwbc-gains", "--help")
    check("VALUE," not in r.stdout and "V1" not in r.stdout, "rwbc-gains usage shows lists")
    r = env.run("rwbc-gains", "set", "no.such.parameter=1", *env.dom())
    check(r.returncode == 2, "an unknown parameter must be rejected (exit 2)")


def test_cyclone_goal(env):
    env.start_service()
    r = env.run("rwbc-cyclone-goal", "--tcp", "right", "--position", "0.1", "0", "0.05",
                "--relative", "--duration", "1.5", *env.dom(), "--timeout", "60", timeout=180)
    check(r.returncode == 0, "the Cyclone client's goal was not reached")
    check("SUCCEEDED" in r.stdout, "no SUCCEEDED status printed")


def read_csv(path):
    with open(path) as f:
        lines = f.read().splitlines()
    names = lines[0].split(",")
    return [dict(zip(names, line.split(","))) for line in lines[1:]]


def test_record(env):
    env.start_service()
    summary = os.path.join(env.tmp, "summary.json")
    r = env.run("rwbc-record", "--count", "500", "--check", "--out-dir", env.tmp, "--summary",
                summary, *env.dom(), "--timeout", "30", timeout=180)
    check(r.returncode == 0, "rwbc-record's count check failed")
    with open(summary) as f:
        s = json.load(f)
    check(s["state"]["received"] == 500 and s["state"]["missing"] == 0, f"summary {s}")
    check(len(read_csv(os.path.join(env.tmp, "state.csv"))) == 500, "CSV rows != 500")

    # --count is exact; --duration is plant time (state_hz 100 in service.yaml: 100 samples a
    # second); diagnostics cover the same steps. A goal id of ~1.2e17 is written exactly.
    goal_id = "123456789012345678"
    for prefix, option, value, rows in (("n50_", "--count", "50", 50),
                                        ("t1_", "--duration", "1", 100)):
        if prefix == "t1_":  # a goal running (5 s of plant time) while the second one records
            r = env.run("rwbc-goal", "tcp", "--tcp", "right", "--position", "0", "0", "0.01",
                        "--relative", "--duration", "5", "--id", goal_id, "--wait", "accepted",
                        *env.dom(), "--timeout", "60", timeout=180)
            check(r.returncode == 0, "the goal to record was not accepted")
        rec = env.start("rwbc-record", option, value, "--out-dir", env.tmp, "--prefix", prefix,
                        *env.dom(), "--timeout", "30")
        rec.wait(timeout=180)
        check(rec.returncode == 0, f"rwbc-record {option} {value} exited {rec.returncode}")
        state = read_csv(os.path.join(env.tmp, prefix + "state.csv"))
        diagnostics = read_csv(os.path.join(env.tmp, prefix + "diagnostics.csv"))
        stamps = [int(row["stamp_ns"]) for row in state]
        steps = [int(row["step"]) for row in state]
        print(f"{option} {value}: {len(state)} state rows over {(stamps[-1] - stamps[0]) * 1e-9:.3f}"
              f" s of plant time, {len(diagnostics)} diagnostics rows", flush=True)
        check(len(state) == rows, f"{option} {value}: {len(state)} state rows, expected {rows}")
        if option == "--duration":
            check(stamps[-1] - stamps[0] < 1e9, "--duration 1 covered 1 s or more")
        check(diagnostics and all(steps[0] <= int(d["step"]) <= steps[-1] for d in diagnostics),
              f"{option}: diagnostics rows outside the state rows' steps {steps[0]}..{steps[-1]}")
    ids = {row["right_goal_id"] for row in state}
    check(goal_id in ids, f"goal id {goal_id} not written exactly: right_goal_id values {ids}")


def test_scenario(env):
    if not os.access(env.exe("rwbc-service"), os.X_OK):
        raise Skip("rwbc-service is not built yet")
    out = os.path.join(env.tmp, "scenario")
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..",
                          "clients", "scenarios", "run_scenario.py")
    python = "/usr/bin/python3" if os.access("/usr/bin/python3", os.X_OK) else sys.executable
    r = subprocess.run([python, script, "reach-and-return", "--build-dir",
                        os.path.dirname(env.bin), "--out", out, "--domain", str(env.domain)],
                       env=env.env, capture_output=True, text=True, timeout=600)
    print(r.stdout, r.stderr, flush=True)
    check(r.returncode == 0, f"run_scenario.py exited {r.returncode}")
    for png in ("tcp_error.png", "task_torques.png", "base_motion.png"):
        path = os.path.join(out, "reach-and-return", png)
        check(os.path.getsize(path) > 1000, f"{png} missing or empty")
    check("result: OK, all goals reached" in r.stdout, "the summary does not report the goals reached")
    # The paper's experiments through the real processes, each judged by its own figures
    # (run_scenario.py's evaluate_fig14/16/17: the limits of issue 4's in-process tests).
    # fig16 runs with its own plant world (no table), service bound and the left TCP released.
    r = subprocess.run([python, script, "fig14", "fig16", "fig17", "--build-dir",
                        os.path.dirname(env.bin), "--out", out, "--domain", str(env.domain)],
                       env=env.env, capture_output=True, text=True, timeout=1200)
    print(r.stdout, r.stderr, flush=True)
    expected_checks = {"fig14": 3, "fig16": 5, "fig17": 6}
    for name, count in expected_checks.items():
        with open(os.path.join(out, name, "summary.json")) as f:
            s = json.load(f)
        for png in ("tcp_error.png", "task_torques.png", "base_motion.png"):
            path = os.path.join(out, name, png)
            check(os.path.getsize(path) > 1000, f"{name} {png} missing or empty")
        check(not s["error"], f"{name} stopped: {s['error']}")
        check(len(s["checks"]) == count,
              f"{name}: expected its {count} figures, got {[c['name'] for c in s['checks']]}")
        failed = [f"{c['name']} = {c['value']} (limit {c['limit']})" for c in s["checks"]
                  if not c["ok"]]
        check(not failed, f"{name}: {failed}")
        check(all(g["reached"] for g in s["goals"] if g["required"]), f"{name} goals {s['goals']}")
    check(r.returncode == 0, f"run_scenario.py fig14 fig16 fig17 exited {r.returncode}")


def domain_transport_files(domain):
    """The shared-memory transport files of DDS domain `domain` in /dev/shm: ports
    (fastrtps_port<N>, N in Fast DDS's 7400 + 250 domain + 0..249), their lock files and mutexes,
    as {name: has a lock file} for the ports and a list of all names."""
    first = 7400 + 250 * domain
    names, ports = [], {}
    for name in sorted(os.listdir("/dev/shm")):
        base = name[4:] if name.startswith("sem.") else name
        for suffix in ("_mutex", "_el", "_sl"):
            if base.endswith(suffix):
                base = base[:-len(suffix)]
        digits = base[len("fastrtps_port"):]
        if base.startswith("fastrtps_port") and digits.isdigit() and \
                first <= int(digits) < first + 250:
            names.append(name)
            if name == base:
                ports[name] = False
    for name in names:
        for suffix in ("_el", "_sl"):
            if name.endswith(suffix) and name[:-3] in ports:
                ports[name[:-3]] = True
    return ports, names


def test_shm_clean(env):
    """With the shared-memory profile (config/dds/loopback-shm.xml; the default loopback.xml uses
    none), kill -9 of rwbc-service leaves, besides its own files, the ports of its live peers: it
    held them open, so when a peer later closes its port it removes its lock file but not the port
    (Fast DDS counts the dead process's reference). `fastdds shm clean` looks only at ports with a
    lock file; `rwbc-shm-clean --idle-domain` removes these too.
    The kill -9 of a shared-memory peer is what this test is about, so it meets the hazard that
    made loopback.xml drop shared memory: a service killed while it holds a port mutex leaves the
    plant to terminate at its exit (Fast DDS: "Interprocess mutex timeout when locking. Possible
    deadlock: owner died without unlocking?", exit -6; 2 runs in 15 on a loaded host). Which of
    the two exits happens depends on where the kill lands, so both are accepted, the abort only
    with that message; the ports and their cleanup are checked either way. (Stopping the plant
    with SIGSTOP before the kill did not avoid it: 2 aborts in 12, one of them EINTR.)"""
    env.env["FASTRTPS_DEFAULT_PROFILES_FILE"] = os.path.join(env.config, "dds", "loopback-shm.xml")
    env.start_service()
    service = next(p for name, p, _ in env.children if name == "rwbc-service")
    plant, plant_log = next((p, log) for name, p, log in env.children if name == "rwbc-plant")
    r = env.run("rwbc-echo", "state", "--count", "1", *env.dom(), "--timeout", "20")
    check(r.returncode == 0, "no state from the service before the kill")
    service.kill()
    service.wait(timeout=10)
    plant.send_signal(signal.SIGINT)
    plant.wait(timeout=20)
    if plant.returncode != 0:
        plant_log.flush()
        with open(plant_log.name, "rb") as f:
            text = f.read().decode(errors="replace")
        owner_died = "owner died without unlocking" in text
        check(plant.returncode == -signal.SIGABRT and owner_died,
              f"rwbc-plant exited {plant.returncode} after SIGINT, and not the known abort on the "
              f"dead service's port mutex:\n{text[-2000:]}")
        print("rwbc-plant aborted at its exit on the dead service's port mutex (the known hazard)",
              flush=True)
    # Every process of the domain has exited (the clients ran to their end).
    ports, names = domain_transport_files(env.domain)
    print(f"domain {env.domain} after the kill and the plant's exit: {names}", flush=True)
    orphans = [p for p, locked in ports.items() if not locked]
    check(orphans, "no port without a lock file was left: the leak this test is about did not "
          f"happen (Fast DDS changed?), files: {names}")
    r = env.run("rwbc-shm-clean", "--idle-domain", str(env.domain))
    check(r.returncode == 0, f"rwbc-shm-clean exited {r.returncode}")
    for port in orphans:
        check(f"removed {port}" in r.stdout, f"rwbc-shm-clean did not report removing {port}")
    _, left = domain_transport_files(env.domain)
    check(not left, f"transport files of domain {env.domain} left after rwbc-shm-clean: {left}")


TESTS = {
    "help": test_help,
    "bad_args": test_bad_args,
    "push_moves_link": test_push_moves_link,
    "cyclone_to_fastdds": test_cyclone_to_fastdds,
    "goal": test_goal,
    "cyclone_goal": test_cyclone_goal,
    "record": test_record,
    "scenario": test_scenario,
    "shm_clean": test_shm_clean,
}


DOMAIN_BLOCKS = 22
DOMAIN_BLOCK_ENV = "RWBC_TEST_DOMAIN_BLOCK"
_domain_lock_fd = None  # held open: the block is ours until this process exits


def domain_block():
    """The block of DDS domain ids (10 + 10 b .. 19 + 10 b) this test holds alone on the host.

    The same lock files as tests/support/test_domain_block.hpp, so C++ and Python tests running at
    once never share a domain: an exclusive flock on <tmp>/rwbc-test-domains/block-<b>.lock, the
    first free block from pid mod 22. Falls back to pid mod 22 (with a line saying so) if no block
    is free within two minutes or the files cannot be opened."""
    global _domain_lock_fd
    inherited = os.environ.get(DOMAIN_BLOCK_ENV)
    if inherited is not None and inherited.isdigit() and int(inherited) < DOMAIN_BLOCKS:
        return int(inherited)
    folder = os.path.join(tempfile.gettempdir(), "rwbc-test-domains")
    try:
        os.makedirs(folder)
        os.chmod(folder, 0o1777)
    except OSError:
        pass
    pid = os.getpid()
    give_up = time.monotonic() + 120
    opened_any = True
    while opened_any and time.monotonic() < give_up:
        opened_any = False
        for i in range(DOMAIN_BLOCKS):
            b = (pid + i) % DOMAIN_BLOCKS
            path = os.path.join(folder, f"block-{b}.lock")
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError:
                try:
                    fd = os.open(path, os.O_RDONLY)
                except OSError:
                    continue
            opened_any = True
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                continue
            _domain_lock_fd = fd
            return b
        time.sleep(0.1)
    print(f"no DDS domain block free or lockable in {folder}; using pid mod {DOMAIN_BLOCKS}, "
          "which another test may share", file=sys.stderr)
    return pid % DOMAIN_BLOCKS


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("test", choices=sorted(TESTS))
    parser.add_argument("--bin", required=True)
    parser.add_argument("--config", required=True)
    parser.add_argument("--domain-offset", type=int, required=True)
    args = parser.parse_args()
    # In 10..229, from a block no other test on the host holds (as IntegrationDomain in C++).
    args.domain = 10 + 10 * domain_block() + args.domain_offset % 10
    with tempfile.TemporaryDirectory(prefix="rwbc_clients_") as tmp:
        env = Env(args, tmp)
        try:
            TESTS[args.test](env)
        except Skip as e:
            print(f"SKIPPED: {e}")
            return SKIP
        except (Failure, subprocess.TimeoutExpired) as e:
            print(f"FAILED: {e}")
            return 1
        finally:
            env.stop_all()
    print("PASSED")
    return 0


if __name__ == "__main__":
    sys.exit(main())
