"""Histograms of a vsgrasp-latency run: latency_plot.py RUN_DIR -> RUN_DIR/latency_hist.png.

Reads the per-sample CSVs vsgrasp-latency wrote (images.csv, commands.csv,
controller.csv, floor.csv); one panel per stage, log-scaled counts so the tail
that sets p99 and max is visible.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def columns(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = {}
    for row in rows:
        for k, v in row.items():
            if v not in ("", None):
                try:
                    out.setdefault(k, []).append(float(v))
                except ValueError:
                    out.setdefault(k, []).append(v)
    return out


def main(run_dir):
    images = columns(os.path.join(run_dir, "images.csv"))
    commands = columns(os.path.join(run_dir, "commands.csv"))
    controller = columns(os.path.join(run_dir, "controller.csv"))
    floor_rows = columns(os.path.join(run_dir, "floor.csv"))
    panels = []
    for k in ("capture_to_perception_rx", "perception_rx_to_detection_published",
              "detection_published_to_controller", "controller_to_command_published",
              "capture_to_command_published", "sim_render", "transport_image",
              "transport_detections"):
        panels.append((k, images.get(k, [])))
    for k in ("command_published_to_applied", "transport_command"):
        panels.append((k, commands.get(k, [])))
    panels.append(("controller compute (bound)", controller.get("compute_ms_bound", [])))
    panels.append(("controller lateness (bound)", controller.get("lateness_ms_bound", [])))
    kinds = floor_rows.get("kind", [])
    rtts = floor_rows.get("rtt_ms", [])
    for kind in ("image", "detections", "command"):
        panels.append(("floor RTT " + kind, [r for k, r in zip(kinds, rtts) if k == kind]))
    n = len(panels)
    cols = 4
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows))
    for ax, (name, values) in zip(axes.flat, panels):
        values = [v for v in values if isinstance(v, float)]
        if values:
            ax.hist(values, bins=60, color="tab:blue")
            ax.set_yscale("log")
            s = sorted(values)
            p99 = s[max(0, -(-99 * len(s) // 100) - 1)]
            ax.axvline(p99, color="tab:red", lw=1, label="p99 %.2f" % p99)
            ax.legend(fontsize=7)
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("ms", fontsize=7)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.tight_layout()
    out = os.path.join(run_dir, "latency_hist.png")
    fig.savefig(out, dpi=90)
    print("vsgrasp-latency: wrote " + out)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: latency_plot.py RUN_DIR")
    main(sys.argv[1])
