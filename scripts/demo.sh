#!/usr/bin/env bash
# Installs what is needed, builds vida, and runs the demo: synthetic spectrum-compatible
# records (vida makes them; no external data), the paper's span, a small gap x COR grid at
# Sa(T1) = 1.3 g, and the record-mean O1 and n_imp per design point.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
vida=build/cli/vida
out=demo
mkdir -p "$out"
"$vida" model info configs/paper.yaml
echo
"$vida" records generate --out "$out/records" --count 3 --duration 40 --seed 1
echo
printf "%8s %6s %10s %10s %12s\n" "gap (m)" "COR" "mean O1" "mean n_imp" "cpu (ms)"
for gap in 0.04 0.06 0.08; do
  for cor in 0.2 0.5 0.8; do
    sum_o1=0; sum_n=0; sum_cpu=0; n=0
    for rec in "$out"/records/*.AT2; do
      json=$("$vida" simulate --model configs/paper.yaml --record "$rec" --gap $gap --cor $cor --sa 1.3)
      read -r o1 nimp cpu < <(python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["o1"], d["n_imp"], d["cpu_seconds"])' <<<"$json")
      sum_o1=$(python3 -c "print($sum_o1 + $o1)"); sum_n=$((sum_n + nimp))
      sum_cpu=$(python3 -c "print($sum_cpu + $cpu)"); n=$((n + 1))
    done
    python3 -c "print('%8.3f %6.2f %10.4f %10.1f %12.2f' % ($gap, $cor, $sum_o1/$n, $sum_n/$n, 1e3*$sum_cpu/$n))"
  done
done
