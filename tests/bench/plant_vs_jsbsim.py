#!/usr/bin/env python3
"""Plant speed beside JSBSim's, measured in one run: physics steps per CPU second of
`pacflyer-plant bench --rate 1000` (in process, 1 kHz physics, one `Simulation::step` per
physics step with the sensor outputs; hovering and cruising) and of JSBSim 1.3 from PyPI at dt 1 ms (`FGFDMExec.run()`
from Python, one call per step) flying its F450 quadcopter (hovering at 300 ft on its stability
augmentation and a throttle altitude hold) and the c172x (trimmed by JSBSim at 100 kt, 4000 ft). Prints steps/s of each and the ratios: the plant's
hover to the F450's, its cruise to the c172x's.

    python3 tests/bench/plant_vs_jsbsim.py [--seconds 30] [--rounds 3]

The script creates a virtual environment (default target/bench-venv) and installs the pinned
JSBSim wheel into it, builds the plant in release mode, then alternates the measurements
`--rounds` times and keeps each one's best round: on a shared machine other processes only
ever slow a run down, so the fastest of a few is the closest to the program's own cost. CPU
time (not wall time) is the base of the figures; the load average before and after is printed
with them. Not a test: the figures depend on the machine."""

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
JSBSIM_REQUIREMENT = "jsbsim==1.3.3"
DT_S = 0.001

# The JSBSim side runs in the venv's interpreter: this script calls itself with --jsbsim.
JSBSIM_CASES = {
    # model: (initial AGL ft, initial true airspeed kt)
    "F450": (300.0, 0.0),
    "c172x": (4000.0, 100.0),
}
# The F450 hovers on its stability augmentation (as in the F450 test script that ships with
# JSBSim) with an altitude hold on the throttle, updated every HOLD_STEPS steps so the Python
# side costs nothing measurable: hover throttle and gains found by trial (it holds within a
# few ft of 300 ft).
HOLD_STEPS = 50
F450_HOVER_THROTTLE = 0.415
F450_THROTTLE_PER_FT = 0.002
F450_THROTTLE_PER_FPS = 0.01
# The c172x flies JSBSim's own full trim at 100 kt (throttle about 0.75, level).
C172X_THROTTLE_GUESS = 0.8


def jsbsim_steps_per_cpu_s(model, seconds):
    import jsbsim

    agl_ft, vt_kts = JSBSIM_CASES[model]
    # JSBSim prints loader warnings and a banner (C++ side): keep them out of the report.
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
        try:
            fdm = jsbsim.FGFDMExec(None)
            fdm.set_debug_level(0)
            fdm.load_model(model)
            fdm.set_dt(DT_S)
            fdm["ic/h-agl-ft"] = agl_ft
            fdm["ic/vt-kts"] = vt_kts
            fdm["ic/psi-true-deg"] = 0.0
            fdm.run_ic()
            fdm["propulsion/set-running"] = -1
            if model == "F450":
                fdm["fcs/ScasEngage"] = 1
                throttle = F450_HOVER_THROTTLE
            else:
                throttle = C172X_THROTTLE_GUESS
            for i in range(4):
                fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle
            if model == "c172x":
                fdm["simulation/do_simple_trim"] = 1
        finally:
            for fd, s in zip((1, 2), saved):
                os.dup2(s, fd)
                os.close(s)
    blocks = int(round(seconds / DT_S / HOLD_STEPS))
    run = fdm.run
    c0 = time.process_time()
    for _ in range(blocks):
        for _ in range(HOLD_STEPS):
            run()
        if model == "F450":
            h, hdot = fdm["position/h-agl-ft"], fdm["velocities/h-dot-fps"]
            th = F450_HOVER_THROTTLE + F450_THROTTLE_PER_FT * (agl_ft - h) - F450_THROTTLE_PER_FPS * hdot
            th = min(max(th, 0.0), 1.0)
            for i in range(4):
                fdm[f"fcs/throttle-cmd-norm[{i}]"] = th
    cpu_s = time.process_time() - c0
    n = blocks * HOLD_STEPS
    return {
        "steps": n,
        "cpu_s": cpu_s,
        "steps_per_cpu_s": n / cpu_s,
        "sim_s": fdm.get_sim_time(),
        "agl_ft_at_end": fdm["position/h-agl-ft"],
        "kt_at_end": fdm["velocities/vt-fps"] / 1.6878,
    }


def venv_python(venv):
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    have = subprocess.run([str(py), "-c", "import jsbsim; print(jsbsim.__version__)"],
                          capture_output=True, text=True)
    if have.returncode != 0 or have.stdout.strip() != JSBSIM_REQUIREMENT.split("==")[1]:
        subprocess.run([str(py), "-m", "pip", "install", "-q", JSBSIM_REQUIREMENT], check=True)
    return py


def plant_binary():
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "pacflyer-plant"], cwd=ROOT, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "pacflyer-plant"


def plant_steps_per_cpu_s(binary, seconds):
    # The kernel's thread CPU clock is good to scheduler ticks: runs of a few tenths of a second
    # at least.
    out = subprocess.run([str(binary), "bench", "--rate", "1000", "--seconds", str(seconds),
                          "--in-process-only"],
                         capture_output=True, text=True, check=True).stdout
    figures = {}
    for line in out.splitlines():
        m = re.match(r"in process, (\w+)\s+(\d+) steps\s+([\d.]+) s wall.*?([\d.]+) s CPU", line)
        if m:
            steps, cpu_s = int(m[2]), float(m[4])
            figures[m[1]] = {"steps": steps, "cpu_s": cpu_s, "steps_per_cpu_s": steps / cpu_s,
                             "wall_s": float(m[3])}
    if not {"hover", "cruise"} <= figures.keys():
        raise SystemExit(f"unexpected bench output:\n{out}")
    return figures


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--jsbsim":
        print(json.dumps(jsbsim_steps_per_cpu_s(sys.argv[2], float(sys.argv[3]))))
        return
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per measurement")
    ap.add_argument("--plant-seconds", type=float, default=300.0,
                    help="simulated seconds per plant measurement (it is the faster one)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds; the best of each is kept")
    ap.add_argument("--venv", type=Path, default=ROOT / "target" / "bench-venv")
    a = ap.parse_args()
    py = venv_python(a.venv)
    binary = plant_binary()
    load0 = os.getloadavg()
    best = {}
    for _ in range(a.rounds):
        plant = plant_steps_per_cpu_s(binary, a.plant_seconds)
        runs = {"plant hover": plant["hover"], "plant cruise": plant["cruise"]}
        for model in JSBSIM_CASES:
            # In the venv's directory: JSBSim's c172x writes its output CSV to the working
            # directory.
            out = subprocess.run([str(py), os.path.abspath(__file__), "--jsbsim", model, str(a.seconds)],
                                 capture_output=True, text=True, check=True,
                                 cwd=a.venv).stdout
            runs[f"JSBSim {model}"] = json.loads(out.strip().splitlines()[-1])
        for k, v in runs.items():
            if k not in best or v["steps_per_cpu_s"] > best[k]["steps_per_cpu_s"]:
                best[k] = v
    load1 = os.getloadavg()
    hover = best["plant hover"]["steps_per_cpu_s"]
    cruise = best["plant cruise"]["steps_per_cpu_s"]
    f450 = best["JSBSim F450"]["steps_per_cpu_s"]
    c172 = best["JSBSim c172x"]["steps_per_cpu_s"]
    print(f"dt 1 ms, {a.plant_seconds:g} simulated s per plant run, {a.seconds:g} per JSBSim run, best of {a.rounds} rounds, "
          f"{os.cpu_count()} CPUs, load average {load0[0]:.2f} before, {load1[0]:.2f} after")
    for k, v in best.items():
        where = (f"   (at the end: {v['agl_ft_at_end']:.0f} ft AGL, {v['kt_at_end']:.0f} kt)"
                 if "agl_ft_at_end" in v else "")
        print(f"{k:<16} {v['steps_per_cpu_s']:>10.0f} steps per CPU s{where}")
    print(f"plant hover / JSBSim F450 (both hovering)   {hover / f450:.2f}")
    print(f"plant cruise / JSBSim c172x (both cruising) {cruise / c172:.2f}")
    print(f"plant cruise / JSBSim F450                  {cruise / f450:.2f}")
    print(json.dumps({
        "plant_hover_steps_per_cpu_s": round(hover),
        "plant_cruise_steps_per_cpu_s": round(cruise),
        "jsbsim_f450_steps_per_cpu_s": round(f450),
        "jsbsim_c172x_steps_per_cpu_s": round(c172),
        "plant_hover_over_f450": round(hover / f450, 2),
        "plant_cruise_over_c172x": round(cruise / c172, 2),
        "load_average_before": load0[0],
        "load_average_after": load1[0],
    }))


if __name__ == "__main__":
    main()
