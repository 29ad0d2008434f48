#!/usr/bin/env bash
# deploy/systemd units pass `systemd-analyze verify` (the template as an instance), with the
# vida path pointed at the binary just built.
# Usage: systemd_test.sh VIDA_BINARY SOURCE_DIR
set -euo pipefail
vida=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed "s|/usr/local/bin/vida|$vida|" "$src/deploy/systemd/vida-scheduler.service" > "$tmp/vida-scheduler.service"
sed "s|/usr/local/bin/vida|$vida|" "$src/deploy/systemd/vida-worker@.service" > "$tmp/vida-worker@.service"
cp "$tmp/vida-worker@.service" "$tmp/vida-worker@rack-01.service"
out=$(systemd-analyze verify "$tmp/vida-scheduler.service" "$tmp/vida-worker@rack-01.service" 2>&1) || {
  echo "$out"; echo "1 passed, 1 failed"; exit 1; }
# verify prints problems without failing on some of them: any line naming our units fails.
if grep -E "vida-(scheduler|worker)" <<<"$out"; then echo "0 passed, 1 failed"; exit 1; fi
echo "systemd-analyze verify: both units clean"
echo "1 passed, 0 failed"
