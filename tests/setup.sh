#!/usr/bin/env bash
# Installs everything the tests need on a fresh machine (idempotent; quick when done already).
set -euo pipefail
need_apt=()
command -v avr-gcc >/dev/null || need_apt+=(gcc-avr avr-libc binutils-avr)
command -v qemu-system-avr >/dev/null || need_apt+=(qemu-system-misc)
command -v simavr >/dev/null || need_apt+=(simavr)
# The board simulator (firmware/boardsim) links simavr's library.
[ -f /usr/include/simavr/sim_avr.h ] || need_apt+=(libsimavr-dev)
# The campaign test's single-node cluster (tests/slurm/setup-cluster.sh configures it).
command -v slurmctld >/dev/null || need_apt+=(slurm-wlm)
command -v munged >/dev/null || need_apt+=(munge)
if [ ${#need_apt[@]} -gt 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need_apt[@]}"
fi
rustup component list --toolchain nightly --installed 2>/dev/null | grep -q '^rust-src' \
    || rustup component add rust-src --toolchain nightly
# Coverage-guided fuzzing (fuzz/run.sh): cargo-fuzz, built from crates.io (about 1 min).
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --version 0.13.2 --locked
rustup component list --installed | grep -q '^clippy' || rustup component add clippy
rustup component list --installed | grep -q '^rustfmt' || rustup component add rustfmt
python3 -m pip install -q --disable-pip-version-check -r gcs-scripts/requirements.txt
