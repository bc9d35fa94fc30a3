#!/usr/bin/env bash
# Coverage-guided fuzzing with libFuzzer (cargo-fuzz on nightly; tests/setup.sh installs
# cargo-fuzz). The targets' bodies are in fuzz/src/ (one file each); README.md, "Fuzzing",
# says more.
#
#   fuzz/run.sh build                    build every target (once; `run` builds too)
#   fuzz/run.sh TARGET SECONDS [OPTS]    fuzz TARGET for SECONDS, OPTS passed to libFuzzer
#   fuzz/run.sh list                     the targets
#
# Starts from the committed seeds (fuzz/corpus/TARGET) and past failures
# (fuzz/regressions/TARGET); what it learns goes to fuzz/libfuzzer/corpus/TARGET (not
# committed), a failing input to fuzz/libfuzzer/artifacts/TARGET/. Exit status: libFuzzer's
# (0: no failure within the time).
set -euo pipefail
cd "$(dirname "$0")/.."
# Optimised, with debug assertions and overflow checks (the core's debug_assert!s are
# invariants too), AddressSanitizer (cargo-fuzz's default: the core has unsafe code).
flags=(--fuzz-dir fuzz/libfuzzer -O --debug-assertions)
case "${1:-}" in
    build) exec cargo +nightly fuzz build "${flags[@]}" ;;
    list) exec cargo +nightly fuzz list --fuzz-dir fuzz/libfuzzer ;;
    ""|-h|--help) sed -n '2,13p' "$0"; exit 2 ;;
esac
target=$1
seconds=${2:?seconds}
shift 2
work=fuzz/libfuzzer/corpus/$target
artifacts=fuzz/libfuzzer/artifacts/$target
mkdir -p "$work" "$artifacts"
dirs=("$work" "fuzz/corpus/$target")
[ -d "fuzz/regressions/$target" ] && dirs+=("fuzz/regressions/$target")
status=0
# -timeout: one input running 10 s is a hang (the core promises bounded work per call).
cargo +nightly fuzz run "${flags[@]}" "$target" "${dirs[@]}" -- \
    -max_total_time="$seconds" -timeout=10 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "$@" || status=$?
if [ "$status" -ne 0 ]; then
    echo "fuzz/run.sh: $target failed; the input is in $artifacts/." >&2
    echo "Keep it as a regression test (replayed by cargo test -p pacflyer-fuzz):" >&2
    echo "  mkdir -p fuzz/regressions/$target && cp $artifacts/<file> fuzz/regressions/$target/" >&2
fi
exit "$status"
