#!/bin/bash
# Runs vida's counterpart of every number and figure of Aloschi, Andreotti & Bursi (2023) under
# both impact laws and writes docs/paper-comparison.md (paper value, vida values, verdict, reason).
#
#   scripts/reproduce-paper.sh                           # build/cli/vida, ../shared/records
#   scripts/reproduce-paper.sh --vida PATH --records DIR --out FILE --jobs 2
#   scripts/reproduce-paper.sh --quick --out /tmp/p.md   # 2 records, 4 IDA levels: checks the script
#   scripts/reproduce-paper.sh --keep                    # keep the scratch folder (databases, JSON)
#
# It builds nothing: build vida first (cmake --build build --target vida). Everything runs in a
# scratch folder outside the tree (mktemp -d, or --scratch DIR); only the page is written.
# scripts/reproduce_paper.py holds the table logic (standard library + sqlite3 only).
set -euo pipefail

top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
vida="$top/build/cli/vida"
records="$top/../shared/records"
out="$top/docs/paper-comparison.md"
scratch=""
jobs=2
quick=0
keep=0
args=("$@")

usage() { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; }
die() { echo "reproduce-paper.sh: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --vida) [ $# -ge 2 ] || die "--vida needs a path"; vida=$2; shift 2 ;;
    --records) [ $# -ge 2 ] || die "--records needs a folder"; records=$2; shift 2 ;;
    --out) [ $# -ge 2 ] || die "--out needs a file"; out=$2; shift 2 ;;
    --scratch) [ $# -ge 2 ] || die "--scratch needs a folder"; scratch=$2; shift 2 ;;
    --jobs) [ $# -ge 2 ] || die "--jobs needs a number"; jobs=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    --keep) keep=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "--jobs: '$jobs' is not a positive integer"
[ -x "$vida" ] || die "--vida: '$vida' is not an executable (build it: cmake --build build --target vida)"
[ -f "$records/paper-set.json" ] || die "--records: '$records' has no paper-set.json (the shared records folder)"
records=$(cd "$records" && pwd)
vida=$(cd "$(dirname "$vida")" && pwd)/$(basename "$vida")
py=/usr/bin/python3
helper="$top/scripts/reproduce_paper.py"

if [ -z "$scratch" ]; then
  scratch=$(mktemp -d "${TMPDIR:-/tmp}/vida-paper.XXXXXX")
else
  mkdir -p "$scratch"
  scratch=$(cd "$scratch" && pwd)
fi
case "$scratch/" in "$top"/*) die "--scratch: '$scratch' is inside the tree; use a folder outside it" ;; esac
if [ "$keep" -eq 0 ]; then trap 'rm -rf "$scratch"' EXIT; fi

start=$EPOCHREALTIME
step() { awk -v t0="$start" -v t1="$EPOCHREALTIME" -v m="$*" 'BEGIN { printf "[%6.1f s] %s\n", t1 - t0, m }' >&2; }
run() {  # run LOG CMD...: the command's output goes to LOG; on failure, its tail and exit 1
  local log=$1; shift
  if ! "$@" >"$log" 2>&1; then
    echo "reproduce-paper.sh: failed: $*" >&2
    tail -20 "$log" >&2
    exit 1
  fi
}

quickflag=()
[ "$quick" -eq 1 ] && quickflag=(--quick)
step "vida: $vida ($("$vida" --version 2>&1 | head -1)); records: $records; scratch: $scratch"

step "model: modes of the span with and without the rack masses"
run "$scratch/model.log" "$vida" model info "$top/configs/paper.yaml" --json
cp "$scratch/model.log" "$scratch/model.json"
sed 's/, mass: 11440}/}/' "$top/configs/paper.yaml" >"$scratch/springs-only.yaml"
grep -q 'mass: 11440' "$scratch/springs-only.yaml" && die "springs-only variant: the rack masses are still there"
run "$scratch/model-springs.json" "$vida" model info "$scratch/springs-only.yaml" --json

step "waves: dispersion (Eqs. 5-8, seven internal damping ratios, and external damping) and 40-span FRFs (Eq. 9)"
zetas=0,0.005,0.01,0.02,0.03,0.05,0.1
run "$scratch/dispersion.json" "$vida" dispersion "$top/configs/paper.yaml" --zeta "$zetas" \
  --csv "$scratch/dispersion.csv" --json
run "$scratch/dispersion-ext.json" "$vida" dispersion "$top/configs/paper.yaml" --zeta 0,0.01,0.05 \
  --damping external --csv "$scratch/dispersion-ext.csv" --json
df=0.05
[ "$quick" -eq 1 ] && df=0.5
run "$scratch/frf-rigid.log" "$vida" frf "$top/configs/paper.yaml" --spans 40 --zeta 0.01 --df "$df" \
  --csv "$scratch/frf-rigid.csv"
run "$scratch/frf-rack.log" "$vida" frf "$top/configs/paper.yaml" --spans 40 --rack --zeta 0.01 \
  --df "$df" --csv "$scratch/frf-rack.csv"

# The four campaigns (the paper's designs and vida's own picks, under each law), then those made
# from them: another count step, the paper's count as O2 and EDP, other damping fits. One that
# starts from another's database runs only its stages again (the same jobs are stored).
"$py" "$helper" configs --top "$top" --scratch "$scratch" "${quickflag[@]}" >"$scratch/campaigns.tsv"
while IFS=$'\t' read -r name config from; do
  if [ "$from" != "-" ]; then
    # SQLite's backup: the copy holds what the WAL holds too.
    "$py" -c 'import sqlite3, sys; sqlite3.connect(sys.argv[1]).backup(sqlite3.connect(sys.argv[2]))' \
      "$scratch/$from.db" "$scratch/$name.db"
  fi
  step "campaign $name: vida run $(basename "$config") (CCD, surrogate, Pareto, IDA, fragility)"
  run "$scratch/$name.log" "$vida" run "$config" --db "$scratch/$name.db" --workers "$jobs" \
    --records "$records"
done <"$scratch/campaigns.tsv"

step "single runs: Table 3 CPU (exact and Newmark 1e-5 s), Kriging checks, Lyapunov exponents"
"$py" "$helper" sims --vida "$vida" --top "$top" --records "$records" --scratch "$scratch" \
  --jobs "$jobs" "${quickflag[@]}"

elapsed=$(awk -v t0="$start" -v t1="$EPOCHREALTIME" 'BEGIN { printf "%.1f", t1 - t0 }')
step "writing $out"
"$py" "$helper" build --vida "$vida" --top "$top" --records "$records" --scratch "$scratch" \
  --out "$out" --elapsed "$elapsed" --jobs "$jobs" --command "$(echo "scripts/reproduce-paper.sh ${args[*]}" | sed 's/ *$//')" \
  "${quickflag[@]}"
step "done"
