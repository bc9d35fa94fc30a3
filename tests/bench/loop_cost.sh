#!/usr/bin/env bash
# Control-loop cost of the autopilot core on the host, in counted instructions (callgrind), not
# wall time: the same binary and inputs give the same count on a loaded machine.
#
#   bash tests/bench/loop_cost.sh [--hold-s S]
#
# Runs `loop-cost` (a hover flight: pre-arm wait, QLOITER take-off to 20 m, hold; core and plant
# library in one process) twice under callgrind: once counting only inside
# `harness::feed_core` (everything the core does per 2 ms plant step: sensor intake, estimation,
# control, mixer, ground-side bookkeeping) and once counting everything. Prints instructions per
# core step, per simulated second and the core's share of the whole simulation.
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v valgrind >/dev/null || { echo "valgrind is needed (apt install valgrind)" >&2; exit 2; }
target="${CARGO_TARGET_DIR:-target}"
cargo build --release -q -p pacflyer-tests --bin loop-cost
bin="$target/release/loop-cost"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run() { # $1 = out file, rest = extra valgrind args
    local out="$1"; shift
    # shellcheck disable=SC2086 # the flight's options, split on purpose
    valgrind --tool=callgrind --callgrind-out-file="$out" "$@" "$bin" $flight_args \
        >"$out.json" 2>"$out.log" || { cat "$out.log" >&2; exit 1; }
}
total_ir() { sed -n 's/^summary: *\([0-9]*\).*/\1/p; s/^totals: *\([0-9]*\).*/\1/p' "$1" | head -1; }
flight_args="$*"
run "$tmp/core.out" --toggle-collect='*feed_core*'
run "$tmp/all.out"
python3 - "$tmp" "$(total_ir "$tmp/core.out")" "$(total_ir "$tmp/all.out")" <<'PY'
import json, sys
tmp, core_ir, all_ir = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
flight = json.loads(open(f"{tmp}/core.out.json").read().strip().splitlines()[-1])
steps, sim_s = flight["core_steps"], flight["sim_s"]
fast = flight["fast_loop_hz"] * sim_s
res = {
    "sim_s": sim_s,
    "core_steps": steps,
    "core_instructions_per_step": round(core_ir / steps),
    "core_instructions_per_fast_loop_period": round(core_ir / fast),
    "core_instructions_per_sim_s": round(core_ir / sim_s),
    "core_share_of_simulation": round(core_ir / all_ir, 4),
}
for k, v in res.items():
    print(f"{k:>40} = {v}")
print(json.dumps(res))
PY
