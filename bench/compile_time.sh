#!/usr/bin/env bash
# The first run's wall time: ./scripts/demo.sh on a fresh copy of the committed tree (what a
# fresh clone holds), with a fresh build directory and no compiler cache (CCACHE_DISABLE=1, no
# launcher), on a machine with the packages installed. Prints the demo's wall time, the
# build's share of it, the CPU time of it all (user + system of every process: on a shared,
# loaded machine the figure that compares), and the 10 slowest translation units (from
# ninja's .ninja_log).
#
# Usage: bench/compile_time.sh [REV]     REV: the commit to measure (default HEAD)
# Environment: KEEP=1 keeps the copy (its path is printed). report/node_modules is copied from
# this checkout when it is there (npm's download is not compile time); otherwise demo.sh's
# setup step runs `npm ci`.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
rev="${1:-HEAD}"
work="$(mktemp -d /tmp/vida-compile-time.XXXXXX)"
cleanup() { [ "${KEEP:-0}" = 1 ] && echo "kept: $work" || rm -rf "$work"; }
trap cleanup EXIT
git -C "$here" archive "$rev" | tar -x -C "$work"
if [ -d "$here/report/node_modules" ]; then cp -a "$here/report/node_modules" "$work/report/"; fi
# The shared records are found next to the tree (../shared); the demo needs none.
cd "$work"
export CCACHE_DISABLE=1
unset CMAKE_CXX_COMPILER_LAUNCHER CMAKE_C_COMPILER_LAUNCHER
start=$(date +%s.%N)
./scripts/demo.sh > demo.log 2>&1 || { tail -30 demo.log; echo "compile_time: demo.sh failed" >&2; exit 1; }
end=$(date +%s.%N)
# The children's user and system time: bash's `times`, second line (in this shell: in a
# command substitution's subshell it would count no children).
times > times.txt
cpu=$(sed -n 2p times.txt | awk '{ t = 0; for (i = 1; i <= 2; ++i) { split($i, p, "m"); t += p[1] * 60 + p[2] } print t }')
log=build/.ninja_log
python3 - "$log" "$start" "$end" "$rev" "$(git -C "$here" rev-parse --short "$rev")" "$cpu" <<'EOF'
import sys
log, start, end, rev, short = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4], sys.argv[5]
cpu = float(sys.argv[6])
rows = {}
for line in open(log):
    if line.startswith("#"):
        continue
    f = line.rstrip("\n").split("\t")
    if len(f) < 4:
        continue
    rows[f[3]] = (int(f[0]), int(f[1]))  # the last build of each output
first = min(s for s, _ in rows.values())
last = max(e for _, e in rows.values())
tus = sorted(((e - s) / 1000.0, out) for out, (s, e) in rows.items() if out.endswith(".o"))
total_cpu = sum(t for t, _ in tus)
print(f"commit {short} ({rev}): demo.sh wall time {end - start:.1f} s, CPU time {cpu:.1f} s")
print(f"  build (ninja, first to last edge): {(last - first) / 1000.0:.1f} s; "
      f"{len(tus)} translation units, {total_cpu:.1f} s of compiler time in all")
print("  10 slowest translation units (s):")
for t, out in tus[::-1][:10]:
    print(f"    {t:7.1f}  {out}")
EOF
