#!/usr/bin/env bash
# The HTML report and the live status page in headless Chromium (tests/report_test.mjs): a
# demo campaign with every stage, a bifurcation campaign, the paper's (with ../shared), a nodal-velocity campaign whose impacts
# add energy, the same as a schema-version-1 database, and a running campaign's live page.
# Keeps a screenshot of the demo report as build/report-screenshot.png (the CI artifact).
# Usage: report_test.sh VIDA_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
vida=$1
src=$2
build=$3
tmp=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]:-}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"' EXIT
# The demo campaign with its surrogate validated on 12 designs and its fronts also simulated on a
# 5 x 5 x 3 grid and checked.
sed 's/^  pareto: {\(.*\)}$/  validation: {points: 12}\n  pareto: {\1, source: both, direct_grid: [5, 5, 3]}/' "$src/configs/demo.yaml" > "$tmp/demo.yaml"
grep -q "source: both" "$tmp/demo.yaml"
"$vida" run "$tmp/demo.yaml" --db "$tmp/demo.db" > /dev/null
"$vida" report --db "$tmp/demo.db" -o "$tmp/demo.html"
sed -e 's/points: 200/points: 12/' -e 's/transient_periods: 100/transient_periods: 20/' -e 's/kept_periods: 100/kept_periods: 10/' \
  "$src/configs/bifurcation.yaml" > "$tmp/bif.yaml"
"$vida" run "$tmp/bif.yaml" --db "$tmp/bif.db" > /dev/null
"$vida" report --db "$tmp/bif.db" -o "$tmp/bif.html"
model=$(python3 -c "import sys; print(open(sys.argv[1]).read().split('model:')[1].split('records:')[0])" "$src/configs/demo.yaml")
# Under the nodal-velocity law, whose impacts add energy (docs/demands.md, section 5), with the
# fragility stage on the bending stress: the banner, and IDA curves in MPa.
printf 'campaign: {name: nodal}\nmodel:%s\nrecords:\n  synthetic: {count: 3, seed: 1, duration: 6, dt: 0.005, target: {ntc: {ag: 0.551, f0: 2.339, tc_star: 0.547, soil: A}}}\nintensity: {measure: sa_t1}\ndesign:\n  type: grid\n  factors: {gap: [0.04, 0.06], cor: [0.9], sa: [2.0]}\nintegrator: {type: exact, impact_law: nodal_velocity}\nstages:\n  ida: {designs: [[0.05, 0.9]], sa: {from: 0.5, to: 4.0, count: 8}}\n  fragility: {edp: max_bending_stress, window: 3, thresholds: {from: 2.0e7, to: 1.2e8, count: 5}, method: moments}\n' \
  "$model" > "$tmp/nodal.yaml"
"$vida" run "$tmp/nodal.yaml" --db "$tmp/nodal.db" > /dev/null 2>&1
"$vida" report --db "$tmp/nodal.db" -o "$tmp/nodal.html"
# A campaign in PGV (docs/intensity.md): its IDA and fragility axes name the measure and m/s.
printf 'campaign: {name: pgv}\nmodel:%s\nrecords:\n  synthetic: {count: 3, seed: 1, duration: 6, dt: 0.005}\nintensity: {measure: pgv}\ndesign:\n  type: grid\n  factors: {gap: [0.04, 0.06], cor: [0.5], sa: [0.5]}\nstages:\n  ida: {designs: [[0.05, 0.5]], sa: {from: 0.1, to: 2.0, count: 8}}\n  fragility: {edp: n_imp, window: 1, levels: 4, method: moments}\n' \
  "$model" > "$tmp/pgv.yaml"
"$vida" run "$tmp/pgv.yaml" --db "$tmp/pgv.db" > /dev/null 2>&1
"$vida" report --db "$tmp/pgv.db" -o "$tmp/pgv.html"
# The same campaign as vida-engine 0.1 stored it (schema version 1), read as it is.
/usr/bin/python3 "$src/tests/v1_database.py" "$tmp/nodal.db" "$tmp/old.db"
"$vida" report --db "$tmp/old.db" -o "$tmp/old.html"
# The paper's campaign (configs/paper.yaml on the real records, its grids smaller): the report
# sets the paper's numbers beside vida's. Skipped without the shared records (required in CI).
shared=${VIDA_SHARED_DIR:-$src/../shared}
paper=()
if [ -d "$shared/records" ]; then
  sed -e 's/validation: {points: 30, seed: 1}/validation: {points: 4, seed: 1}/' -e 's/grid: 41,/grid: 21,/' \
    -e 's/sa: {from: 0.25, to: 7.5, count: 30}/sa: {from: 0.25, to: 7.5, count: 8}/' -e 's/count: 30}$/count: 12}/' \
    "$src/configs/paper.yaml" > "$tmp/paper.yaml"
  grep -q "count: 8}" "$tmp/paper.yaml"
  "$vida" run "$tmp/paper.yaml" --db "$tmp/paper.db" --records "$shared/records" > /dev/null 2>&1
  "$vida" report --db "$tmp/paper.db" -o "$tmp/paper.html"
  paper=(--paper --histories --ida-records 8 --fractiles "$tmp/paper.html")
elif [ -n "${CI:-}" ]; then
  echo "FAIL: $shared/records is absent and CI is set: the paper's report not checked"; exit 1
else
  echo "SKIP: $shared/records is absent: the paper's report not checked"
fi
# A campaign that runs for a while, watched live.
printf 'campaign: {name: live}\nmodel:%s\nrecords:\n  synthetic: {count: 1, duration: 2}\ndesign: {type: benchmark, jobs: 200, work_s: 0.15}\nexecution: {heartbeat_s: 0.2, liveness: 10}\n' \
  "$model" > "$tmp/live.yaml"
port=$(python3 -c "import socket; s=socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
zport=$(python3 -c "import socket; s=socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
"$vida" scheduler --allow-test-jobs "$tmp/live.yaml" --db "$tmp/live.db" --bind "tcp://127.0.0.1:$zport" --http "127.0.0.1:$port" --quiet \
  > "$tmp/live.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do grep -q "listening on" "$tmp/live.log" && break; sleep 0.1; done
"$vida" worker --allow-test-jobs --connect "tcp://127.0.0.1:$zport" --threads 1 --name live-1 > /dev/null 2>&1 &
pids+=($!)
node "$src/tests/report_test.mjs" --demands --ida-axis n_imp --im-axis "Sa(T1), g" --front-check --fractiles --validation --fragility-check \
  --histories "$tmp/demo.html" "$tmp/bif.html" "${paper[@]}" \
  --demands --warn nodal_velocity --ida-axis "max_bending_stress, MPa" \
  --fragility-axis "threshold (max_bending_stress, Pa)" "$tmp/nodal.html" \
  --im-axis "PGV, m/s" "$tmp/pgv.html" \
  --missing "results of vida-engine 0.1.0" "$tmp/old.html" --live "http://127.0.0.1:$port/" \
  --shot "$build/report-screenshot.png"
