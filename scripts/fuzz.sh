#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) into build-fuzz/ and runs each for a
# bounded time (default 30 s) on a scratch copy of its seed corpus. A crash input is copied
# to fuzz/regressions/TARGET/ (replayed by ctest from then on) and the script fails.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
cmake -S . -B build-fuzz -G Ninja -DVIDA_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null
cmake --build build-fuzz --parallel "$(nproc)" --target fuzz_decode fuzz_campaign fuzz_records
status=0
for t in fuzz_decode fuzz_campaign fuzz_records; do
  work=$(mktemp -d)
  cp -r "fuzz/corpus/$t/." "$work/"
  crashes=$(mktemp -d)
  echo "== $t: ${seconds} s"
  if ! ./build-fuzz/fuzz/$t "$work" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
       -timeout=10 -artifact_prefix="$crashes/" -print_final_stats=1 2> "$crashes/log"; then
    status=1
    tail -40 "$crashes/log"
    for f in "$crashes"/crash-* "$crashes"/leak-* "$crashes"/timeout-* "$crashes"/oom-*; do
      [ -e "$f" ] || continue
      cp "$f" "fuzz/regressions/$t/"
      echo "kept $(basename "$f") in fuzz/regressions/$t/"
    done
  else
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$crashes/log" | tr '\n' ' '
    echo
  fi
  rm -rf "$work" "$crashes"
done
exit $status
