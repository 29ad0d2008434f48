# Sourced by scripts/fuzz_ci.sh and scripts/fuzz.sh.
# fuzz_pass TARGET CRASHES HINT ARGS...: runs build-fuzz/fuzz/TARGET with ARGS (crash inputs
# written to CRASHES/), prints its executions and peak memory, or on failure the end of its log
# and one line per crash input: "FAIL: TARGET crashes on FILE" followed by HINT. Returns 1 on
# failure. A command prefix (setarch -R) may be given in the array FUZZ_PREFIX.
fuzz_pass() {
  local t=$1 crashes=$2 hint=$3
  shift 3
  local log="$crashes/fuzz.log"
  if ! ${FUZZ_PREFIX[@]+"${FUZZ_PREFIX[@]}"} "./build-fuzz/fuzz/$t" "$@" -max_len=65536 -rss_limit_mb=2048 \
       -artifact_prefix="$crashes/" -print_final_stats=1 > "$log" 2>&1; then
    tail -40 "$log"
    local f
    for f in "$crashes"/crash-* "$crashes"/leak-* "$crashes"/timeout-* "$crashes"/oom-*; do
      [ -e "$f" ] || continue
      echo "FAIL: $t crashes on $f ($hint: cp $f fuzz/regressions/$t/)"
    done
    return 1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$log" | tr '\n' ' '
  echo
}
