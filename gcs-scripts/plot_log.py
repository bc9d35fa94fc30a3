#!/usr/bin/env python3
"""Plots an onboard log (.bin, ArduPilot DataFlash) as MAVExplorer does with its flight-mode
shading: attitude (ATT), altitude (QTUN, BARO, GPS), airspeed and ground speed (ARSP, CTUN,
GPS) and throttle (QTUN), over time since boot, the background coloured by flight mode (MODE).

Usage: plot_log.py LOG.bin [-o OUT.png]   (default: LOG.png beside the log)

Reads the log with pymavlink's DFReader, so it plots any ArduPilot log with these records as
well as PacFlyer's (SITL: STATE_DIR/logs/00000001.BIN; MAVProxy `log download`)."""

import argparse
import sys
from pathlib import Path

from pymavlink import DFReader, mavutil

SERIES = {
    "ATT": ["Roll", "Pitch", "DesRoll", "DesPitch"],
    "QTUN": ["Alt", "DAlt", "ThO"],
    "BARO": ["Alt"],
    "GPS": ["Alt", "Spd"],
    "ARSP": ["Airspeed"],
    "CTUN": ["As"],
}


def read(path):
    """{(record, field): ([t_s], [value])} and the mode changes [(t_s, name)]."""
    log = DFReader.DFReader_binary(str(path), zero_time_base=True)
    data = {(r, f): ([], []) for r, fields in SERIES.items() for f in fields}
    modes = []
    names = mavutil.mode_mapping_bynumber(mavutil.mavlink.MAV_TYPE_FIXED_WING) or {}
    while True:
        m = log.recv_msg()
        if m is None:
            return data, modes
        kind = m.get_type()
        t = getattr(m, "TimeUS", None)
        if t is None:
            continue
        t *= 1e-6
        if kind == "MODE":
            modes.append((t, names.get(m.ModeNum, str(m.ModeNum))))
        for f in SERIES.get(kind, ()):
            data[(kind, f)][0].append(t)
            data[(kind, f)][1].append(getattr(m, f))


def plot(path, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data, modes = read(path)
    if not data[("ATT", "Roll")][0]:
        sys.exit(f"{path}: no ATT records")
    end = max(ts[-1] for ts, _ in data.values() if ts)
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(10, 9))
    panels = [
        ("attitude, deg", [("ATT", "Roll"), ("ATT", "DesRoll"), ("ATT", "Pitch"),
                           ("ATT", "DesPitch")]),
        ("altitude, m", [("QTUN", "Alt"), ("QTUN", "DAlt"), ("BARO", "Alt")]),
        ("speed, m/s", [("ARSP", "Airspeed"), ("CTUN", "As"), ("GPS", "Spd")]),
        ("throttle, %", [("QTUN", "ThO")]),
    ]
    palette = plt.get_cmap("Pastel1").colors
    colours = {}
    for ax, (label, keys) in zip(axes, panels):
        for key in keys:
            ts, vs = data[key]
            if ts:
                ax.plot(ts, vs, lw=1, label=".".join(key))
        for i, (t0, name) in enumerate(modes):
            t1 = modes[i + 1][0] if i + 1 < len(modes) else end
            c = colours.setdefault(name, palette[len(colours) % len(palette)])
            ax.axvspan(t0, t1, color=c, alpha=0.6, lw=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=4)
    for t0, name in modes:
        axes[0].annotate(name, (t0, 1.0), xycoords=("data", "axes fraction"), fontsize=8,
                         va="bottom", rotation=0)
    axes[-1].set_xlabel("time since boot, s")
    fig.suptitle(Path(path).name, y=0.995)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("-o", "--out", type=Path)
    a = ap.parse_args()
    out = plot(a.log, a.out or a.log.with_suffix(".png"))
    print(out)


if __name__ == "__main__":
    main()
