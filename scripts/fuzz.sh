#!/usr/bin/env bash
# Exploratory fuzzing: runs each libFuzzer target (clang, ASan + UBSan; scripts/fuzz_build.sh)
# for a bounded time (default 30 s) from a scratch copy of its seed corpus, from the seed
# VIDA_FUZZ_SEED (default 1, printed; give another to explore further). Time-bounded, so not
# deterministic: it is never part of .ci/run (CI runs scripts/fuzz_ci.sh). It never writes
# into the source tree: crash inputs stay in build-fuzz/crashes/TARGET/ and the script fails
# and prints the `cp` that keeps one as a regression in fuzz/regressions/TARGET/ (replayed by
# ctest and scripts/fuzz_ci.sh from then on); do that once the bug is fixed.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/fuzz_lib.sh
seconds=${1:-30}
seed=${VIDA_FUZZ_SEED:-1}
./scripts/fuzz_build.sh
status=0
for t in fuzz_decode fuzz_campaign fuzz_records; do
  work=$(mktemp -d)
  cp -r "fuzz/corpus/$t/." "$work/"
  crashes=build-fuzz/crashes/$t
  mkdir -p "$crashes"
  echo "== $t: ${seconds} s from seed $seed"
  fuzz_pass "$t" "$crashes" "once fixed, keep it" "$work" -seed="$seed" -max_total_time="$seconds" -timeout=10 || status=1
  rm -rf "$work"
done
exit $status
