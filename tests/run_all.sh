#!/usr/bin/env bash
# Runs every test of the project on a fresh machine, installing what it needs first.
# Called by .ci/run; README.md documents it. Each stage prints a banner; any failure stops it.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never

stage() { printf '\n===== %s (%s) =====\n' "$*" "$(date -u +%T)"; }

stage "setup"
bash tests/setup.sh

stage "format and lint"
# Every path cited in docs and comments exists in this clone (about a second).
python3 tests/check_doc_paths.py
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings

stage "firmware for the ArduPilot Mega 2.5 (ATmega2560): lint, build, size, cycles, QEMU/simavr tests"
(cd firmware && cargo fmt -- --check && cargo clippy --release --all-targets -- -D warnings \
    && cargo build --release && ./size-report.py --report-only && ./bench.py --if-fits)
# Before the cargo stage: the board simulator's tests (firmware/boardsim, in both) run the
# release ELF built here.
python3 -m pytest -q -rxX firmware/tests

stage "unit, in-process flight and end-to-end tests (cargo)"
cargo test --workspace 2>&1 | tee /tmp/pacflyer-cargo-test.log
# One closing line for the CI reader: totals across all test binaries.
awk '/^test result:/ {p+=$4; f+=$6} END {printf "cargo tests: %d passed, %d failed\n", p, f}' /tmp/pacflyer-cargo-test.log

stage "coverage-guided fuzzing (libFuzzer on nightly): six targets, 20 s each"
# fuzz/ci.sh: one build (3 min from clean at load 4-5, up to 9 on a loaded machine), then
# two targets at a time (67 s). The targets' bodies and seeds are replayed on stable by the
# cargo stage above (fuzz/tests/replay.rs).
bash fuzz/ci.sh 20

stage "campaign on a real single-node Slurm cluster (slurm-wlm, munge on localhost)"
# Sets the cluster up (tests/slurm/setup-cluster.sh), flies a 16-run campaign locally and as a
# Slurm job array with one shard cancelled and resubmitted, and compares the merged runs
# (15-17 s once the packages are installed). The scenario binary is the one `cargo test`
# built above.
PACFLYER_SCENARIO="${CARGO_TARGET_DIR:-target}/debug/scenario" python3 -m pytest -q -rxX tests/slurm
bash tests/slurm/setup-cluster.sh stop

stage "autopilot core for the ATmega2560 (avr-none)"
(cd autopilot && RUSTFLAGS="-C target-cpu=atmega2560" cargo +nightly build --release --lib \
    --no-default-features --target avr-none -Z build-std=core)

stage "SITL end-to-end: the real processes with pymavlink, MAVSDK 4 and MAVProxy"
# `cargo test --workspace` already built target/debug/pacflyer-sitl (test profile, opt-level 2)
# for the pacflyer-sitl crate's process tests; `cargo build --bin` would compile the dependencies
# again with another feature set (no dev-dependencies: 5 minutes on 2 cores). This is a no-op
# check that the binary is current.
cargo test --workspace --no-run -q
PACFLYER_SITL="${CARGO_TARGET_DIR:-target}/debug/pacflyer-sitl" python3 -m pytest -q -rxX gcs-scripts/tests

stage "all done"
