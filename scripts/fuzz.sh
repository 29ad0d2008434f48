#!/usr/bin/env bash
# Exploratory fuzzing: runs each libFuzzer target (clang, ASan + UBSan; scripts/fuzz_build.sh)
# for a bounded time (default 30 s) from a scratch copy of its seed corpus, with a random seed,
# so each run tries different inputs. It never writes into the source tree: crash inputs stay
# in build-fuzz/crashes/TARGET/ and the script fails and prints the `cp` that keeps one as a
# regression in fuzz/regressions/TARGET/ (replayed by ctest and scripts/fuzz_ci.sh from then
# on); do that once the bug is fixed. CI runs the deterministic scripts/fuzz_ci.sh instead.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/fuzz_lib.sh
seconds=${1:-30}
./scripts/fuzz_build.sh
status=0
for t in fuzz_decode fuzz_campaign fuzz_records; do
  work=$(mktemp -d)
  cp -r "fuzz/corpus/$t/." "$work/"
  crashes=build-fuzz/crashes/$t
  mkdir -p "$crashes"
  echo "== $t: ${seconds} s"
  fuzz_pass "$t" "$crashes" "once fixed, keep it" "$work" -max_total_time="$seconds" -timeout=10 || status=1
  rm -rf "$work"
done
exit $status
