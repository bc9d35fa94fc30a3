#!/usr/bin/env python3
"""Figures of a campaign: reads DIR/runs.jsonl, writes PNGs into DIR, prints their names.

Called by `scenario report DIR` (tests/src/campaign_report.rs), which passes the figures of
merit to draw as `--metric KEY=LABEL`. Per scenario: a histogram and the empirical CDF of each
figure it reports; over all runs with wind axes: the pass rate over wind speed x direction
(polar map, one cell per value pair); and the pass rate per value of every other swept axis.
"""

import argparse
import json
import math
import os
import sys
from collections import OrderedDict, defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    runs = []
    with open(path) as f:
        for line in f:
            if line.strip():
                runs.append(json.loads(line))
    return runs


def slug(s):
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in s)


def metric_figures(runs, metrics, out_dir):
    names = []
    scenarios = sorted({r["scenario"] for r in runs})
    for s in scenarios:
        rs = [r for r in runs if r["scenario"] == s]
        present = []
        for key, label in metrics:
            vals = sorted(
                r["metrics"][key]
                for r in rs
                if isinstance(r["metrics"].get(key), (int, float))
                and math.isfinite(r["metrics"][key])
            )
            if vals:
                present.append((key, label, vals))
        if not present:
            continue
        fig, axes = plt.subplots(len(present), 2, figsize=(10, 2.6 * len(present)), squeeze=False)
        for row, (key, label, vals) in zip(axes, present):
            row[0].hist(vals, bins=min(30, max(5, len(vals) // 3)), color="tab:blue")
            row[0].set_xlabel(label)
            row[0].set_ylabel("runs")
            n = len(vals)
            row[1].step(vals, [(i + 1) / n for i in range(n)], where="post", color="tab:blue")
            row[1].set_xlabel(label)
            row[1].set_ylabel("fraction of runs <= x")
            row[1].set_ylim(0, 1.02)
            row[1].grid(True, alpha=0.3)
        fig.suptitle(f"{s}: {len(rs)} runs")
        fig.tight_layout()
        name = f"metrics-{slug(s)}.png"
        fig.savefig(os.path.join(out_dir, name), dpi=90)
        plt.close(fig)
        names.append(name)
    return names


def wind_map(runs, out_dir):
    cells = defaultdict(lambda: [0, 0])
    for r in runs:
        ax = r.get("axes", {})
        if "wind_speed_m_s" in ax:
            key = (float(ax["wind_speed_m_s"]), float(ax.get("wind_from_deg", 0.0)))
            cells[key][0] += 1
            cells[key][1] += 1 if r.get("pass") else 0
    if len(cells) < 2:
        return []
    speeds = sorted({k[0] for k in cells})
    dirs = sorted({k[1] % 360 for k in cells})
    fig = plt.figure(figsize=(6.5, 6))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    dr = (speeds[1] - speeds[0]) if len(speeds) > 1 else 1.0
    dth = math.radians(360.0 / len(dirs)) if len(dirs) > 1 else 2 * math.pi
    cmap = plt.get_cmap("RdYlGn")
    for (spd, d), (n, p) in cells.items():
        ax.bar(
            math.radians(d % 360),
            dr,
            width=dth * 0.95,
            bottom=spd - dr / 2 if spd > 0 else 0.0,
            color=cmap(p / n),
            edgecolor="k",
            linewidth=0.3,
        )
    ax.set_rlim(0, speeds[-1] + dr / 2)
    ax.set_title("pass rate over wind speed (m/s, radius) and\ndirection it blows from (deg)")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 1))
    fig.colorbar(sm, ax=ax, pad=0.1, shrink=0.8, label="pass rate")
    fig.tight_layout()
    name = "wind-pass-map.png"
    fig.savefig(os.path.join(out_dir, name), dpi=90)
    plt.close(fig)
    return [name]


def axis_pass_rates(runs, out_dir):
    table = OrderedDict()
    for r in runs:
        for k, v in r.get("axes", {}).items():
            if k == "seed":
                continue
            row = table.setdefault(k, OrderedDict()).setdefault(str(v), [0, 0])
            row[0] += 1
            row[1] += 1 if r.get("pass") else 0
    table = OrderedDict((k, v) for k, v in table.items() if len(v) > 1)
    if not table:
        return []
    fig, axes = plt.subplots(len(table), 1, figsize=(8, 2.4 * len(table)), squeeze=False)
    for ax, (k, rows) in zip(axes[:, 0], table.items()):
        labels = list(rows)
        ax.bar(range(len(labels)), [rows[x][1] / rows[x][0] for x in labels], color="tab:green")
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=45 if len(labels) > 8 else 0)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("pass rate")
        ax.set_xlabel(k)
    fig.tight_layout()
    name = "pass-rate-per-axis.png"
    fig.savefig(os.path.join(out_dir, name), dpi=90)
    plt.close(fig)
    return [name]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("dir")
    ap.add_argument("--metric", action="append", default=[], help="KEY=LABEL")
    a = ap.parse_args()
    metrics = [tuple(m.split("=", 1)) if "=" in m else (m, m) for m in a.metric]
    runs = load(os.path.join(a.dir, "runs.jsonl"))
    if not runs:
        sys.exit(f"{a.dir}/runs.jsonl has no runs")
    names = metric_figures(runs, metrics, a.dir) + wind_map(runs, a.dir) + axis_pass_rates(runs, a.dir)
    for n in names:
        print(n)


if __name__ == "__main__":
    main()
