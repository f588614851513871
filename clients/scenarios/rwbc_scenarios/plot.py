"""The plots of a scenario: TCP error, per-task torque norms and base motion for every scenario,
and a figure of its own for Figs. 7, 11-13 and 18 (from evaluate.py's figures)."""

import os
import subprocess
import sys

from .evaluate import fig7_series
from .scenarios import FIG18_TABLE

DPI = 110


def pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        return plt
    except ImportError:
        return None


def plot(run, rec, dt_s, cli, dpi=DPI):
    """Writes tcp_error.png, task_torques.png, base_motion.png and the scenario's own figure.
    Returns the files written. `cli` is run_scenario.py, re-run with the system python3 if this
    one lacks matplotlib."""
    plt = pyplot()
    if plt is None:
        # A python3 of its own (pyenv, venv) lacks Debian's python3-matplotlib: plot with the
        # system interpreter instead.
        system_python = "/usr/bin/python3"
        if os.path.realpath(sys.executable) != os.path.realpath(system_python) and \
                os.access(system_python, os.X_OK):
            r = subprocess.run([system_python, cli, "--plot-only", run.out_dir, "--dt", str(dt_s),
                                "--dpi", str(dpi), "--robot", run.robot.folder],
                               capture_output=True, text=True)
            if r.returncode == 0:
                return [l for l in r.stdout.splitlines() if l.endswith(".png")]
            run.log(f"plotting with {system_python} failed: {r.stderr.strip()}")
        run.log("python3-matplotlib missing: no plots (apt-get install python3-matplotlib)")
        return []
    ctx = Context(run, rec, dt_s, plt, dpi)
    written = [f(ctx) for f in (tcp_error, task_torques, base_motion)]
    own = SCENARIO_PLOTS.get(run.scenario)
    if own and getattr(run, "figures", None):
        written.append(own(ctx))
    return [w for w in written if w]


class Context:
    """What every plot needs: the recordings, one time origin (the first recorded control
    step), the events to mark (pushes, marks, goal starts)."""

    def __init__(self, run, rec, dt_s, plt, dpi):
        self.run, self.rec, self.dt, self.plt, self.dpi = run, rec, dt_s, plt, dpi
        self.state, self.diag, self.truth = rec["state"], rec["diag"], rec["truth"]
        firsts = [c["step"][0] for c in (self.state, self.diag) if c.get("step")]
        self.step0 = min(firsts) if firsts else 0.0
        self.t_origin = self.step0 * dt_s
        self.title = f"rwbc {run.scenario}"
        self.events = list(rec.get("events", []))
        # Goal starts: where a TCP's active goal id changes to a new one in rwbc/state.
        for col in sorted(c for c in self.state if c.endswith("_goal_id")):
            previous = 0.0
            for step, goal in zip(self.state["step"], self.state[col]):
                if goal != previous and goal != 0:
                    self.events.append({"label": f"goal {col[:-len('_goal_id')]}",
                                        "sim_time_s": step * dt_s})
                previous = goal

    def time_axis(self, cols):
        return [(s - self.step0) * self.dt for s in cols.get("step", [])]

    def mark_events(self, ax):
        for e in self.events:
            ax.axvline(e["sim_time_s"] - self.t_origin, color="grey", linestyle=":")
            ax.text(e["sim_time_s"] - self.t_origin, ax.get_ylim()[1], e["label"],
                    fontsize="small", va="top", ha="left", color="grey")

    def save(self, fig, name):
        path = os.path.join(self.run.out_dir, name)
        fig.tight_layout()
        fig.savefig(path, dpi=self.dpi)
        self.plt.close(fig)
        return path


def tcp_error(c):
    if not c.state:
        return None
    t = c.time_axis(c.state)
    fig, (ax1, ax2) = c.plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for col in sorted(k for k in c.state if k.endswith("_pos_err")):
        ax1.plot(t, [1000 * v for v in c.state[col]], label=col[:-len("_pos_err")])
    for col in sorted(k for k in c.state if k.endswith("_rot_err")):
        ax2.plot(t, c.state[col], label=col[:-len("_rot_err")])
    ax1.set_ylabel("position error [mm]")
    ax2.set_ylabel("orientation error [rad]")
    ax2.set_xlabel("time [s]")
    ax1.legend()
    ax1.set_title(f"{c.title}: TCP error (desired - actual)")
    for ax in (ax1, ax2):
        ax.grid(True)
        c.mark_events(ax)
    return c.save(fig, "tcp_error.png")


def task_torques(c):
    if not c.diag:
        return None
    t = c.time_axis(c.diag)
    fig, ax = c.plt.subplots(figsize=(9, 5))
    for col in sorted(k for k in c.diag if k.startswith("task_") and k.endswith("_torque_nm")):
        name = col[len("task_"):-len("_torque_nm")]
        ax.plot(t, c.diag[col], "--" if name == "gravity" else "-", label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|tau_task| [Nm]")
    ax.set_title(f"{c.title}: per-task torque norms")
    ax.grid(True)
    c.mark_events(ax)
    ax.legend(fontsize="small", ncol=2)
    return c.save(fig, "task_torques.png")


def base_motion(c):
    state, truth = c.state, c.truth
    if not (state or truth):
        return None
    fig, (ax1, ax2) = c.plt.subplots(1, 2, figsize=(11, 4.5))
    if state:
        t = c.time_axis(state)
        ax1.plot(t, state["base_x"], label="x (odometry)")
        ax1.plot(t, state["base_y"], label="y (odometry)")
        ax1.plot(t, state["base_theta"], label="theta [rad] (odometry)")
        ax2.plot(state["base_x"], state["base_y"], label="odometry")
    if truth:
        tt = [v - c.t_origin for v in truth["t_s"]]
        ax1.plot(tt, truth["base_x"], "--", label="x (ground truth)")
        ax1.plot(tt, truth["base_y"], "--", label="y (ground truth)")
        ax2.plot(truth["base_x"], truth["base_y"], "--", label="ground truth")
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("[m], [rad]")
    ax1.set_title(f"{c.title}: base pose")
    ax1.grid(True)
    ax1.legend(fontsize="small")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("y [m]")
    ax2.set_title("base path")
    ax2.axis("equal")
    ax2.grid(True)
    ax2.legend(fontsize="small")
    return c.save(fig, "base_motion.png")


def fig7(c):
    """Per zeta, from the push's start: the closest left-right arm pair's distance, the
    self-collision task's torque norm and the smallest self-collision distance (cf. the paper's
    Fig. 7: distance, repulsive and damping forces)."""
    series = fig7_series(c.rec, c.rec["windows"] or c.run.windows, c.dt,
                         c.run.data["pair_hull_prefixes"])
    fig, (ax1, ax2, ax3) = c.plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for s in series:
        label = f"zeta {s['zeta']}"
        if s["pair_distance"]:
            ax1.plot(*zip(*s["pair_distance"]), label=f"{label}: {s['pair']}")
        ax2.plot(s["t"], s["torque"], label=label)
        ax3.plot(s["t"], s["min_distance"], label=label)
    ax1.axhline(0.15, color="grey", linestyle="--", label="d0 0.15 m")
    ax1.set_ylabel("arm pair distance [m]")
    ax1.set_title(f"{c.title}: left forearm pushed onto the right one (gravity compensation)")
    ax2.set_ylabel("|tau_self_collision| [Nm]")
    ax3.set_ylabel("min self-collision\ndistance [m]")
    ax3.set_xlabel("time since the push's start [s]")
    for ax in (ax1, ax2, ax3):
        legend(ax)
    return c.save(fig, "fig7.png")


def fig11_13(c):
    """ICR in the platform frame, of the measured twist and commanded (Figs. 11, 13), steering
    rates measured at the plant and demanded by the controller (Fig. 12), leg extensions with leg
    repulsion (Fig. 13) and the base path against the nominal one."""
    motions = c.run.figures["motions"]
    wheels = c.run.data["wheels"]
    fig, axes = c.plt.subplots(3, 2, figsize=(8.5, 8.5))
    for ax, key, what in ((axes[0][0], "icr", "of the measured twist"),
                          (axes[0][1], "commanded_icr", "commanded (icr_sphere)")):
        for m in motions:
            if m[key]:
                ax.plot([v[1] for v in m[key]], [v[2] for v in m[key]], label=m["label"])
        nominal = motions[0]["icr"]
        if nominal:
            ax.plot([v[3] for v in nominal], [v[4] for v in nominal], "k-.", label="nominal ICR")
        ax.plot([w["xy"][0] for w in wheels], [w["xy"][1] for w in wheels], "ks", label="wheels")
        ax.set_title(f"ICR {what}, platform frame", fontsize="small")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_xlim(-0.5, 1.0)
        ax.set_ylim(-0.8, 0.7)
        ax.set_aspect("equal")
    fig.suptitle(f"{c.title}: ICR avoidance off / on / on with leg repulsion")
    duration = (c.rec["windows"] or c.run.windows)[0]["duration_s"]
    for ax, key, title in ((axes[1][0], "rates", "steering rate measured (front wheels)"),
                           (axes[1][1], "demand", "|steering rate| demanded (front, legs "
                                                  "held)")):
        # The demand of the checked runs (off, on with the legs held): with the legs on it is not
        # bounded (the in-process test's neither), and its spikes would hide the others.
        for m in motions if key == "rates" else motions[:2]:
            for name in c.run.data["passed_wheels"]:
                pts = m[key].get(name, [])
                ax.plot([t - m["t0"] for t, _ in pts], [r for _, r in pts],
                        label=f"{m['label']}: {name}")
        ax.axhline(5.0, color="grey", linestyle="--")
        ax.axhline(-5.0 if key == "rates" else 4.9, color="grey", linestyle="--")
        ax.axvspan(0.15 * duration, duration, color="grey", alpha=0.1)
        ax.set_title(title, fontsize="small")
        ax.set_xlabel("time since the goal's start [s]")
        ax.set_ylabel("rad/s")
    axes[1][1].set_ylim(0.0, 15.0)
    ax = axes[2][0]
    legs = motions[-1]
    for name in (w["name"] for w in wheels):
        ax.plot(legs["leg_t"], [1000 * v for v in legs["legs"][name]], label=f"leg {name}")
    ax.set_title(f"leg extension: {legs['label']} (ground truth)", fontsize="small")
    ax.set_xlabel("time since the goal's start [s]")
    ax.set_ylabel("mm")
    ax = axes[2][1]
    for m in motions:
        ax.plot([p[1] for p in m["path"]], [p[2] for p in m["path"]],
                label=f"{m['label']}: rms {1000 * m['rms_path']:.0f} mm")
    path = motions[0]["path"]
    ax.plot([p[3] for p in path], [p[4] for p in path], "k-.", label="nominal")
    ax.set_title("base path (ground truth)", fontsize="small")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.axis("equal")
    for ax in (a for row in axes for a in row):
        legend(ax)
    return c.save(fig, "fig11_13.png")


def fig18(c):
    """The reach over the table: distances and the obstacle task over time, the right TCP's and
    the base's path seen from the side with the table."""
    state, diag = c.state, c.diag
    w = (c.rec["windows"] or c.run.windows)[0]
    fig, (ax1, ax2) = c.plt.subplots(1, 2, figsize=(12, 4.8))
    t = [v - w["send_s"] for v in diag["t_sim_s"]]
    ax1.plot(t, diag["min_obstacle_distance_m"], label="min obstacle distance [m]")
    ax1.plot(t, diag["min_self_collision_distance_m"], label="min self-collision distance [m]")
    ax1b = ax1.twinx()
    ax1b.plot(t, diag["task_obstacles_torque_nm"], "r:", label="|tau_obstacles| [Nm]")
    ax1b.set_ylabel("|tau_obstacles| [Nm]", color="r")
    ax1.set_xlim(-1.0, w["end_s"] - w["send_s"])
    ax1.set_ylim(0.0, 0.5)
    ax1.set_xlabel("time since the goals were sent [s]")
    ax1.set_ylabel("distance [m]")
    ax1.set_title(f"{c.title}: reach over the table")
    ax1.legend(fontsize="small", loc="upper right")
    ax1.grid(True)
    rows = [i for i, v in enumerate(state["t_s"]) if w["send_s"] <= v <= w["end_s"]]
    ax2.plot([state["right_x"][i] for i in rows], [state["right_z"][i] for i in rows],
             label="right TCP")
    ax2.plot([state["base_x"][i] for i in rows], [0.05] * len(rows), label="base (odometry)")
    x0, top = FIG18_TABLE["front_x_m"], FIG18_TABLE["top_z_m"]
    ax2.add_patch(c.plt.Rectangle((x0, 0.0), FIG18_TABLE["depth_m"], top, color="tan", alpha=0.5,
                                   label="table"))
    ax2.plot([w["target"][0]], [w["target"][2]], "k*", label="object")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("z [m]")
    ax2.set_title("side view (world)")
    ax2.axis("equal")
    ax2.grid(True)
    ax2.legend(fontsize="small")
    return c.save(fig, "fig18.png")


def legend(ax):
    ax.grid(True)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="x-small")


SCENARIO_PLOTS = {"fig7": fig7, "fig11-13": fig11_13, "fig18": fig18}
