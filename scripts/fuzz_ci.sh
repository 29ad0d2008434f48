#!/usr/bin/env bash
# The fuzz check CI runs (scripts/test.sh): the same verdict on every run of the same code.
# Builds the libFuzzer targets (clang, ASan + UBSan; scripts/fuzz_build.sh), then per target:
#   1. replays each file of fuzz/corpus/TARGET and fuzz/regressions/TARGET, one process each;
#   2. fuzzes from them with a fixed seed and a fixed run count, in one process (no -jobs,
#      no corpus reload, no time limit) with address randomisation off (pointer values reach
#      libFuzzer's comparison tables), so the inputs tried are the same every run.
# Nothing is written into the source tree: new corpus entries go to build-fuzz/fuzz-work/TARGET/,
# crash inputs to build-fuzz/crashes/TARGET/ (both emptied first). A crash fails the script
# and names the input. Exploratory fuzzing (timed, random) is scripts/fuzz.sh.
# Usage: scripts/fuzz_ci.sh [RUNS_PER_TARGET]   (default: the table below, ~1 min in all on 2
# cores; seed: VIDA_FUZZ_SEED, default 1)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/fuzz_lib.sh
declare -A runs=([fuzz_decode]=200000 [fuzz_campaign]=40000 [fuzz_records]=200000)
seed=${VIDA_FUZZ_SEED:-1}
./scripts/fuzz_build.sh
# No address randomisation where the kernel allows it (setarch -R); else say so and go on.
FUZZ_PREFIX=(setarch "$(uname -m)" -R)
if ! "${FUZZ_PREFIX[@]}" true 2> /dev/null; then
  echo "fuzz_ci: cannot turn address randomisation off; the fuzz pass may vary between runs"
  FUZZ_PREFIX=()
fi
status=0
for t in fuzz_decode fuzz_campaign fuzz_records; do
  n=${1:-${runs[$t]}}
  bin=./build-fuzz/fuzz/$t
  work=build-fuzz/fuzz-work/$t
  crashes=build-fuzz/crashes/$t
  rm -rf "$work" "$crashes"
  mkdir -p "$work" "$crashes"
  mapfile -d '' inputs < <(find "fuzz/corpus/$t" "fuzz/regressions/$t" -type f -print0 | sort -z)
  echo "== $t: replaying ${#inputs[@]} corpus and regression inputs"
  for f in "${inputs[@]}"; do
    if ! "$bin" -rss_limit_mb=2048 -timeout=60 "$f" > "$crashes/replay.log" 2>&1; then
      status=1
      tail -40 "$crashes/replay.log"
      echo "FAIL: $t crashes on $f"
    fi
  done
  echo "== $t: $n runs from seed $seed"
  fuzz_pass "$t" "$crashes" "keep it as a regression" "$work" "fuzz/corpus/$t" "fuzz/regressions/$t" \
    -seed="$seed" -runs="$n" -reload=0 -timeout=60 || status=1
done
exit $status
