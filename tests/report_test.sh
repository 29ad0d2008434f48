#!/usr/bin/env bash
# The HTML report and the live status page in headless Chromium (tests/report_test.mjs): a
# demo campaign with every stage, a bifurcation campaign, and a running campaign's live page.
# Keeps a screenshot of the demo report as build/report-screenshot.png (the CI artifact).
# Usage: report_test.sh VIDA_BINARY SOURCE_DIR BUILD_DIR
set -euo pipefail
vida=$1
src=$2
build=$3
tmp=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]:-}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"' EXIT
"$vida" run "$src/configs/demo.yaml" --db "$tmp/demo.db" > /dev/null
"$vida" report --db "$tmp/demo.db" -o "$tmp/demo.html"
sed -e 's/points: 200/points: 12/' -e 's/transient_periods: 100/transient_periods: 20/' -e 's/kept_periods: 100/kept_periods: 10/' \
  "$src/configs/bifurcation.yaml" > "$tmp/bif.yaml"
"$vida" run "$tmp/bif.yaml" --db "$tmp/bif.db" > /dev/null
"$vida" report --db "$tmp/bif.db" -o "$tmp/bif.html"
# A campaign that runs for a while, watched live.
model=$(python3 -c "import sys; print(open(sys.argv[1]).read().split('model:')[1].split('records:')[0])" "$src/configs/demo.yaml")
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
node "$src/tests/report_test.mjs" "$tmp/demo.html" "$tmp/bif.html" --live "http://127.0.0.1:$port/" \
  --shot "$build/report-screenshot.png"
