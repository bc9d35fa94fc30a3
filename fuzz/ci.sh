#!/usr/bin/env bash
# CI's fuzz stage (tests/run_all.sh): builds every target once, then fuzzes each for SECONDS
# (default 20), two at a time (libFuzzer uses one core), and prints one line per target:
# executions, libFuzzer's coverage (cov: edges, ft: features) and the result. Fails if any
# target failed, with the end of its log and where its input is.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-20}
logs=$(mktemp -d)
if ! bash fuzz/run.sh build >"$logs/build.log" 2>&1; then
    cat "$logs/build.log"
    exit 1
fi
tail -n 1 "$logs/build.log"
targets=$(bash fuzz/run.sh list)
run() {
    local t=$1
    if bash fuzz/run.sh "$t" "$seconds" >"$logs/$t.log" 2>&1; then
        echo ok >"$logs/$t.rc"
    else
        echo failed >"$logs/$t.rc"
    fi
}
pending=()
for t in $targets; do
    run "$t" &
    pending+=($!)
    if [ ${#pending[@]} -ge 2 ]; then
        wait "${pending[0]}"
        pending=("${pending[@]:1}")
    fi
done
wait
failed=0
for t in $targets; do
    rc=$(cat "$logs/$t.rc")
    last=$(grep -E '^#[0-9]+' "$logs/$t.log" | tail -n 1 | sed -E 's/^#([0-9]+)[[:space:]]+[A-Z]+[[:space:]]+/\1 runs, /')
    printf 'fuzz %-15s %s: %s\n' "$t" "$rc" "$last"
    if [ "$rc" != ok ]; then
        failed=1
        tail -n 40 "$logs/$t.log"
    fi
done
rm -rf "$logs"
exit "$failed"
