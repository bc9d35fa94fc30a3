"""A campaign on a real single-node Slurm cluster (tests/slurm/setup-cluster.sh: Debian's
slurm-wlm and munge on localhost) against the same campaign flown locally: the merged
runs.jsonl holds the same runs with the same figures (runs are deterministic by seed), and a
shard cancelled before it ran is submitted once more and completes.

Needs root (the script installs the packages and runs the daemons). The scenario binary:
$PACFLYER_SCENARIO, else target/debug/scenario (built by `cargo test --workspace`), else
target/release/scenario.
"""

import json
import os
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
STATE = pathlib.Path(os.environ.get("SLURM_STATE_DIR", "/tmp/pacflyer-slurm"))

# 4 seeds x 2 winds x 2 fault scripts = 16 hover-attitude runs (about 0.05 s each).
CAMPAIGN = """
name = "slurm-ci"
scenarios = ["hover-attitude"]
[axes]
seed = { from = 1, to = 4 }
wind_speed_m_s = [0, 5]
wind_from_deg = [135]
fault = ["none", "kick"]
[faults.kick]
pulses = [{ start_s = 10, duration_s = 0.5, torque_body_nm = [0, 0, 2] }]
"""


def scenario_bin():
    env = os.environ.get("PACFLYER_SCENARIO")
    if env:
        return env
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for p in (target / "debug" / "scenario", target / "release" / "scenario"):
        if p.exists():
            return str(p)
    raise FileNotFoundError("no scenario binary: run `cargo test --workspace --no-run` first")


def records(path):
    with open(path) as f:
        recs = [json.loads(line) for line in f if line.strip()]
    # Wall time is the one field that may differ between two flights of the same run.
    return {r["key"]: {k: v for k, v in r.items() if k != "wall_s"} for r in recs}


def squeue(env, job=None):
    args = ["squeue", "-h", "-o", "%i %j %T"] + (["-j", job] if job else [])
    out = subprocess.run(args, env=env, capture_output=True, text=True)
    return [line.split() for line in out.stdout.splitlines()]


def test_slurm_campaign_equals_the_local_one(tmp_path):
    assert os.geteuid() == 0, "the Slurm CI test needs root (it sets up the cluster)"
    subprocess.run(["bash", str(ROOT / "tests/slurm/setup-cluster.sh"), str(STATE)], check=True)
    env = dict(os.environ, SLURM_CONF=str(STATE / "slurm.conf"))
    camp = tmp_path / "c.toml"
    camp.write_text(CAMPAIGN)
    exe = scenario_bin()

    local = tmp_path / "local"
    subprocess.run([exe, "campaign", str(camp), "--out", str(local), "--jobs", "2"], check=True)

    # Three shards of 2 CPUs on a 2-CPU node: one runs at a time, so shard 2 is still pending
    # when it is cancelled here; the campaign must submit it again.
    remote = tmp_path / "slurm"
    p = subprocess.Popen(
        [exe, "campaign", str(camp), "--out", str(remote), "--slurm", "--shards", "3",
         "--cpus-per-task", "2"],
        env=env, stderr=subprocess.PIPE, text=True,
    )
    cancelled = None
    deadline = time.time() + 60
    while cancelled is None and time.time() < deadline and p.poll() is None:
        for job_id, name, state in squeue(env):
            if name == "campaign-slurm-ci":
                base = job_id.split("_")[0]
                subprocess.run(["scancel", f"{base}_2"], env=env, check=True)
                cancelled = base
                break
        time.sleep(0.05)
    _, err = p.communicate(timeout=240)
    sys.stderr.write(err)
    assert p.returncode == 0, err
    assert cancelled is not None, "the job never showed in squeue"
    assert "shard(s) [2] did not finish; submitting them once more" in err, err

    want = records(local / "runs.jsonl")
    got = records(remote / "runs.jsonl")
    assert len(want) == 16
    assert got.keys() == want.keys()
    for k in want:
        assert got[k] == want[k], k
    # The shards partition the runs: each run is in exactly one shard's file.
    per_shard = [records(remote / "shards" / str(i) / "runs.jsonl") for i in range(3)]
    assert sum(len(s) for s in per_shard) == 16
    assert set().union(*[s.keys() for s in per_shard]) == want.keys()
    report = (remote / "report.md").read_text()
    assert "16 runs" in report and "wind-pass-map.png" in report
    assert (remote / "wind-pass-map.png").stat().st_size > 1000
