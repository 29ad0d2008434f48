#!/usr/bin/env bash
# `cmake --install` into a temporary prefix: vida, the configs, the Slurm scripts, the docs and
# the systemd units (their paths pointed at the prefix) land there, and the installed vida runs
# from anywhere on PATH: --help, and a tiny simulation that gives the build tree's numbers.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(readlink -f "$1")
src=$(readlink -f "$2")
tmp=$(mktemp -d /tmp/vida-install.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
p="$tmp/prefix"
cmake --install "$build" --prefix "$p" > "$tmp/install.log" 2>&1 || { cat "$tmp/install.log"; echo "0 passed, 1 failed"; exit 1; }

for f in bin/vida share/vida/slurm/vida-campaign.sbatch share/vida/slurm/vida-workers.sbatch; do
  [ -x "$p/$f" ] && ok || bad "$f is not installed executable"
done
for f in share/vida/configs/demo.yaml share/vida/configs/paper.yaml share/doc/vida/README.md \
  share/doc/vida/guide.md share/doc/vida/deploy.md share/doc/vida/schema.md \
  lib/systemd/system/vida-scheduler.service "lib/systemd/system/vida-worker@.service"; do
  [ -f "$p/$f" ] && ok || bad "$f is not installed"
done
for u in vida-scheduler.service "vida-worker@.service"; do
  unit="$p/lib/systemd/system/$u"
  grep -q "^ExecStart=$p/bin/vida " "$unit" && ! grep -q "/usr/local/bin" "$unit" && ok ||
    bad "$u: ExecStart does not name $p/bin/vida: $(grep ExecStart "$unit")"
  grep -q "^Documentation=file://$p/share/doc/vida/guide.md" "$unit" && ok || bad "$u: Documentation not under the prefix"
done

# On PATH, from another folder: nothing is read from the source or build tree.
cd "$tmp"
help=$(PATH="$p/bin:/usr/bin:/bin" vida --help 2>&1) && grep -q "simulate" <<< "$help" && ok ||
  bad "vida --help from PATH: $help"
args=(simulate --model "$p/share/vida/configs/demo.yaml" --harmonic 2,4,3 --gap 0.03 --cor 0.6)
installed=$(PATH="$p/bin:/usr/bin:/bin" vida "${args[@]}") || bad "installed vida simulate failed"
built=$("$build/cli/vida" "${args[@]}")
same=$(python3 -c "
import json, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
for j in (a, b): j.pop('cpu_seconds', None)
print('same' if a == b and a['n_imp'] > 0 else 'differ: %s / %s' % (a, b))" "$installed" "$built" 2>&1)
[ "$same" = "same" ] && ok || bad "installed simulate vs the build tree's: $same"
echo "install_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
