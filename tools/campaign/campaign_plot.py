"""vsgrasp-campaign-plot: PNG plots of a campaign folder's trials.jsonl.

    vsgrasp-campaign-plot DIR

Writes into DIR:
  success_by_draw.png   success (1) / failure (0) of each trial against what was
                        drawn: start distance, bearing, heading (the simulator's
                        draw), depth guess scale, lighting, object; one marker
                        style per configuration, with the success rate per bin
  cam_error_hist.png    final camera error at the grasp (cm, deg) histograms
                        per configuration
  time_to_grasp_hist.png  sim seconds from the task to the object held
and prints one JSON line: {"plots": [PNG, ...], "skipped": {NAME: why}}.
A plot with no data is skipped with the reason, never faked. Exit status: 0,
or 2 when trials.jsonl is missing or holds no readable trial.
"""

import json
import os
import sys

import matplotlib

matplotlib.use("Agg")  # headless
import matplotlib.pyplot as plt  # noqa: E402

MARKERS = {"default": ("o", "#1f78b4"), "paper": ("s", "#e31a1c")}


def load(path):
    trials = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                t = json.loads(line)
            except ValueError:
                continue  # an interrupted write
            if isinstance(t, dict) and isinstance(t.get("episode"), dict):
                trials.append(t)
    return trials


def drawn(t, key):
    if key == "depth_guess_scale":
        return t.get("depth_guess_scale")
    r = t["episode"].get("randomized")
    if not isinstance(r, dict):
        return None
    return r.get(key)


def cam_error(t, unit):
    e = t["episode"].get("final_cam_error")
    if isinstance(e, dict) and isinstance(e.get(unit), (int, float)):
        return float(e[unit])
    return None


def configs_of(trials):
    names = []
    for t in trials:
        if t["config"] not in names:
            names.append(t["config"])
    return names


def success_by_draw(trials, out):
    keys = [("distance_m", "start distance to the mark (m)", (1.0, 3.0)),
            ("bearing_deg", "bearing about the mark's normal (deg)", (-30, 30)),
            ("heading_deg", "heading off facing the mark (deg)", (-45, 45)),
            ("depth_guess_scale", "depth guess scale (Z* x)", (0.7, 1.3)),
            ("lighting_scale", "lighting scale", (0.6, 1.2))]
    configs = configs_of(trials)
    fig, axes = plt.subplots(2, 3, figsize=(14, 8))
    for ax, (key, label, default_range) in zip(axes.flat, keys):
        for k, c in enumerate(configs):
            xs = [drawn(t, key) for t in trials if t["config"] == c]
            ys = [1.0 if t["episode"].get("success") else 0.0 for t in trials if t["config"] == c]
            pts = [(x, y) for x, y in zip(xs, ys) if isinstance(x, (int, float))]
            if not pts:
                continue
            marker, colour = MARKERS.get(c, ("^", "#33a02c"))
            offset = 0.04 * (k - (len(configs) - 1) / 2)
            ax.scatter([p[0] for p in pts], [p[1] + offset for p in pts], marker=marker, color=colour,
                       alpha=0.7, label=c)
            # Success rate in 4 equal bins over the drawn range.
            lo = min(default_range[0], min(p[0] for p in pts))
            hi = max(default_range[1], max(p[0] for p in pts))
            edges = [lo + (hi - lo) * i / 4 for i in range(5)]
            centres, rates = [], []
            for i in range(4):
                inside = [p[1] for p in pts if edges[i] <= p[0] <= edges[i + 1] and
                          (i == 3 or p[0] < edges[i + 1])]
                if inside:
                    centres.append((edges[i] + edges[i + 1]) / 2)
                    rates.append(sum(inside) / len(inside))
            ax.plot(centres, rates, "-", color=colour, alpha=0.8)
        ax.set_xlabel(label)
        ax.set_ylim(-0.15, 1.15)
        ax.set_yticks([0, 0.5, 1])
        ax.set_ylabel("success (dots) / rate per bin (line)")
        ax.grid(alpha=0.3)
    # Object: success rate per object and configuration, as bars.
    ax = axes.flat[5]
    objects = sorted({t["object"] for t in trials})
    width = 0.8 / max(1, len(configs))
    for k, c in enumerate(configs):
        rates, labels = [], []
        for o in objects:
            sel = [t for t in trials if t["config"] == c and t["object"] == o]
            rates.append(sum(1 for t in sel if t["episode"].get("success")) / len(sel) if sel else 0)
            labels.append("%d/%d" % (sum(1 for t in sel if t["episode"].get("success")), len(sel)))
        xs = [i + (k - (len(configs) - 1) / 2) * width for i in range(len(objects))]
        bars = ax.bar(xs, rates, width=width, color=MARKERS.get(c, ("^", "#33a02c"))[1], alpha=0.8, label=c)
        for b, text in zip(bars, labels):
            ax.text(b.get_x() + b.get_width() / 2, b.get_height() + 0.02, text, ha="center", fontsize=8)
    ax.set_xticks(range(len(objects)))
    ax.set_xticklabels(objects)
    ax.set_ylim(0, 1.15)
    ax.set_ylabel("success rate")
    ax.set_xlabel("object")
    ax.legend(loc="lower right")
    fig.suptitle("success by what was drawn (%d trials)" % len(trials))
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def histograms(trials, out, series, title):
    """series: list of (axis label, function trial -> value or None)."""
    configs = configs_of(trials)
    fig, axes = plt.subplots(1, len(series), figsize=(6 * len(series), 4), squeeze=False)
    any_data = False
    for ax, (label, value) in zip(axes.flat, series):
        for c in configs:
            vals = [value(t) for t in trials if t["config"] == c]
            vals = [v for v in vals if v is not None]
            if not vals:
                continue
            any_data = True
            ax.hist(vals, bins=min(20, max(5, len(vals))), alpha=0.6,
                    color=MARKERS.get(c, ("^", "#33a02c"))[1], label="%s (n=%d)" % (c, len(vals)))
        ax.set_xlabel(label)
        ax.set_ylabel("trials")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    if any_data:
        fig.savefig(out, dpi=90)
    plt.close(fig)
    return any_data


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        sys.stderr.write("usage: vsgrasp-campaign-plot DIR\n")
        return 2
    folder = argv[1]
    path = os.path.join(folder, "trials.jsonl")
    if not os.path.exists(path):
        sys.stderr.write("vsgrasp-campaign-plot: error: no %s\n" % path)
        return 2
    trials = load(path)
    if not trials:
        sys.stderr.write("vsgrasp-campaign-plot: error: %s holds no readable trial\n" % path)
        return 2
    plots, skipped = [], {}
    out = os.path.join(folder, "success_by_draw.png")
    success_by_draw(trials, out)
    plots.append(out)
    out = os.path.join(folder, "cam_error_hist.png")
    if histograms(trials, out, [("final camera error at the grasp (cm)", lambda t: cam_error(t, "cm")),
                                ("final camera error at the grasp (deg)", lambda t: cam_error(t, "deg"))],
                  "camera pose error when the grasp starts (true pose vs the controller's goal)"):
        plots.append(out)
    else:
        skipped["cam_error_hist.png"] = "no trial reached the grasp"
    out = os.path.join(folder, "time_to_grasp_hist.png")

    def grasp_time(t):
        v = t["episode"].get("time_to_grasp_s")
        return float(v) if isinstance(v, (int, float)) else None

    if histograms(trials, out, [("sim seconds from the task to the object held", grasp_time)],
                  "time to grasp"):
        plots.append(out)
    else:
        skipped["time_to_grasp_hist.png"] = "the object was never held"
    print(json.dumps({"plots": plots, "skipped": skipped}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
