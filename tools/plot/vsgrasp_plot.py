"""vsgrasp-plot: turns an LCM log of a run into PNG plots.

    vsgrasp-plot LOG [--out DIR]

Writes into DIR (default: the log's folder):
  features.png     image feature errors e1 (x, y) and e2 over time, phase-shaded
  m00.png          m00 against its goal alpha m00*
  joint_rates.png  the commanded generalized joint rates
  phases.png       the phase timeline
  path.png         the base's path seen from above (odometry, and the true path
                   and mark positions when the log has simulator ground truth)
and prints one JSON line: {"log": PATH, "plots": [PNG, ...], "skipped": {NAME: why}}.
A plot whose channels are absent from the log is skipped with the reason, not
faked. Exit status: 0 on success, 2 when the log is unreadable or holds no
vsgrasp message.
"""

import argparse
import json
import os
import struct
import sys

import matplotlib

matplotlib.use("Agg")  # headless: no display needed
import matplotlib.pyplot as plt  # noqa: E402

import lcmlog  # noqa: E402

try:
    import vsgrasp_lcm  # noqa: E402  (generated at build time; the wrapper sets PYTHONPATH)
except ImportError:
    sys.stderr.write("vsgrasp-plot: error: the generated vsgrasp_lcm Python package is not on "
                     "PYTHONPATH (run the bin/vsgrasp-plot wrapper from the build)\n")
    sys.exit(2)

PHASES = ["IDLE", "SEARCH", "APPROACH", "LOOK", "MOVE", "GRASP", "LIFT", "DELIVER", "DONE",
          "FAILED"]
PHASE_COLOURS = ["#dddddd", "#fde0a0", "#a6cee3", "#b2df8a", "#fb9a99", "#cab2d6", "#ffff99",
                 "#fdbf6f", "#1f78b4", "#e31a1c"]

CHANNEL_TYPES = {
    "SERVO_STATUS": vsgrasp_lcm.servo_status_t,
    "BASE_STATUS": vsgrasp_lcm.base_status_t,
    "SIM_GROUND_TRUTH": vsgrasp_lcm.ground_truth_t,
}


def load(path):
    """Decodes the channels the plots use; counts what could not be decoded."""
    series = {name: [] for name in CHANNEL_TYPES}
    undecodable = 0
    total = 0
    for event in lcmlog.read_events(path):
        total += 1
        msg_type = CHANNEL_TYPES.get(event.channel)
        if msg_type is None:
            continue
        try:
            series[event.channel].append((event.timestamp_us, msg_type.decode(event.data)))
        except (ValueError, struct.error):  # a foreign or corrupt message on our channel
            undecodable += 1
    return series, total, undecodable


def shade_phases(ax, servo, t0):
    """Shades the background by controller phase."""
    if not servo:
        return
    start_t, start_phase = servo[0][0], servo[0][1].phase
    for t, msg in servo[1:] + [(servo[-1][0], None)]:
        if msg is None or msg.phase != start_phase:
            if 0 <= start_phase < len(PHASES):
                ax.axvspan((start_t - t0) / 1e6, (t - t0) / 1e6,
                           color=PHASE_COLOURS[start_phase], alpha=0.35, lw=0)
            if msg is not None:
                start_t, start_phase = t, msg.phase


def save(fig, out_dir, name, written):
    path = os.path.join(out_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)


def main(argv):
    parser = argparse.ArgumentParser(prog="vsgrasp-plot", description=__doc__.split("\n\n")[0])
    parser.add_argument("log", help="an LCM log file (lcm-logger, vsgrasp-launch's lcm.log)")
    parser.add_argument("--out", help="folder for the PNG files (default: the log's folder)")
    args = parser.parse_args(argv)

    try:
        series, total, undecodable = load(args.log)
    except lcmlog.LogError as e:
        sys.stderr.write(f"vsgrasp-plot: error: {e}\n")
        return 2
    if lcmlog.read_events.truncated:
        sys.stderr.write("vsgrasp-plot: warning: the log ends in a partial event (recording "
                         "cut short); plotting the complete events\n")
    if undecodable:
        sys.stderr.write(f"vsgrasp-plot: warning: {undecodable} message(s) on vsgrasp channels "
                         "did not decode as the expected type and were skipped\n")
    if not any(series.values()):
        sys.stderr.write(f"vsgrasp-plot: error: {args.log} holds {total} event(s) but none on "
                         "SERVO_STATUS, BASE_STATUS or SIM_GROUND_TRUTH\n")
        return 2

    out_dir = args.out or os.path.dirname(os.path.abspath(args.log))
    os.makedirs(out_dir, exist_ok=True)
    written, skipped = [], {}
    servo = [(m.utime, m) for _, m in series["SERVO_STATUS"]]
    starts = [s[0][0] for s in ([servo] if servo else []) + [
        [(m.utime, m) for _, m in series[c]] for c in ("BASE_STATUS", "SIM_GROUND_TRUTH")
        if series[c]]]
    t0 = min(starts)

    if servo:
        t = [(u - t0) / 1e6 for u, _ in servo]
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
        ax1.plot(t, [m.e1[0] for _, m in servo], label="e1 x")
        ax1.plot(t, [m.e1[1] for _, m in servo], label="e1 y")
        ax1.set_ylabel("e1 (normalized)")
        ax1.legend(loc="upper right")
        ax2.plot(t, [m.e2_px for _, m in servo], color="C2", label="e2 = m00 - alpha m00*")
        ax2.axhline(0, color="k", lw=0.6)
        ax2.set_ylabel("e2 (px)")
        ax2.set_xlabel("time (s)")
        ax2.legend(loc="upper right")
        for ax in (ax1, ax2):
            shade_phases(ax, servo, t0)
            ax.grid(alpha=0.3)
        ax1.set_title("image feature errors (background: phase)")
        save(fig, out_dir, "features.png", written)

        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(t, [m.m00_px for _, m in servo], label="m00")
        ax.plot(t, [m.m00_goal_px for _, m in servo], "--", label="goal alpha m00*")
        shade_phases(ax, servo, t0)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("area (px)")
        ax.legend(loc="upper left")
        ax.grid(alpha=0.3)
        save(fig, out_dir, "m00.png", written)

        fig, ax = plt.subplots(figsize=(8, 4))
        names = ["theta1 (rad/s)", "d2 (m/s)", "theta3 (rad/s)", "theta4 (rad/s)",
                 "theta5 (rad/s)", "theta6 (rad/s)"]
        for i, name in enumerate(names):
            ax.plot(t, [m.qdot[i] for _, m in servo], label=name)
        shade_phases(ax, servo, t0)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("commanded rate")
        ax.legend(loc="upper right", fontsize=8, ncol=2)
        ax.grid(alpha=0.3)
        save(fig, out_dir, "joint_rates.png", written)

        fig, ax = plt.subplots(figsize=(8, 2.6))
        shade_phases(ax, servo, t0)
        ax.step(t, [m.phase for _, m in servo], where="post", color="k")
        ax.set_yticks(range(len(PHASES)))
        ax.set_yticklabels(PHASES, fontsize=7)
        ax.set_xlabel("time (s)")
        failed = [m.failure_reason for _, m in servo if m.failure_reason]
        ax.set_title("phase timeline" + (f" (failed: {failed[-1]})" if failed else ""))
        save(fig, out_dir, "phases.png", written)
    else:
        for name in ("features.png", "m00.png", "joint_rates.png", "phases.png"):
            skipped[name] = "no SERVO_STATUS in the log"

    base = series["BASE_STATUS"]
    truth = series["SIM_GROUND_TRUTH"]
    if base or truth:
        fig, ax = plt.subplots(figsize=(6, 6))
        if base:
            ax.plot([m.x_m for _, m in base], [m.y_m for _, m in base], label="odometry")
        if truth:
            ax.plot([m.world_T_base.position_m[0] for _, m in truth],
                    [m.world_T_base.position_m[1] for _, m in truth], "--",
                    label="true path (world frame)")
            last = truth[-1][1]
            for obj in last.objects:
                p = obj.world_T_mark.position_m
                ax.plot(p[0], p[1], "o", color="#1f3cc8")
                ax.annotate(obj.id, (p[0], p[1]), textcoords="offset points", xytext=(4, 4))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title("base path from above" + ("; marks: blue dots" if truth else ""))
        ax.legend(loc="best")
        ax.grid(alpha=0.3)
        save(fig, out_dir, "path.png", written)
    else:
        skipped["path.png"] = "no BASE_STATUS or SIM_GROUND_TRUTH in the log"

    print(json.dumps({"log": args.log, "plots": written, "skipped": skipped}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
