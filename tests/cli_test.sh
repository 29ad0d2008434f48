#!/usr/bin/env bash
# End-to-end checks of the vida command line: outputs, JSON shapes, exit codes, bad inputs.
# Usage: cli_test.sh VIDA_BINARY SOURCE_DIR (the shared data from VIDA_SHARED_DIR, else
# SOURCE_DIR/../shared; the checks that read it are skipped without it, and fail in CI)
set -u
vida=$1
src=$2
shared=${VIDA_SHARED_DIR:-$src/../shared}
in_ci() { [ -n "${CI:-}" ] && [ "$CI" != false ] && [ "$CI" != 0 ]; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# expect CODE PATTERN -- command...: exit code and a pattern in stdout+stderr
expect() {
  local code=$1 pattern=$2
  shift 2
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [ "$rc" -ne "$code" ]; then bad "exit $rc, expected $code: $*"; echo "$out" | head -5; return; fi
  if ! grep -qE -- "$pattern" <<<"$out"; then bad "no /$pattern/ in output of: $*"; echo "$out" | head -5; return; fi
  ok
}

json_get() { python3 -c "import json,sys; d=json.load(sys.stdin); print(eval('d'+sys.argv[1]))" "$1"; }

# the release and the engine version its results are made with (scheduler/campaign.h)
ver=$(sed -n 's/^project(vida VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")
expect 0 "^vida $ver \(vida-engine [0-9.]+\)$" "$vida" --version

# model info
expect 0 "T1 = 0.229" "$vida" model info "$src/configs/paper.yaml"
out=$("$vida" model info "$src/configs/paper.yaml" --json)
t1=$(json_get '["t1_s"]' <<<"$out")
python3 -c "assert abs($t1 - 0.2296) < 5e-4, $t1" && ok || bad "t1_s = $t1"
keys=$(json_get '["modes"][0].keys()' <<<"$out")
for k in frequency_hz period_s damping_ratio participation effective_mass_kg; do
  grep -q "$k" <<<"$keys" && ok || bad "modes[0] lacks $k"
done

# records generate + inspect
expect 0 "misfit" "$vida" records generate --out "$tmp/rec" --count 2 --duration 12 --seed 3
[ -f "$tmp/rec/synthetic-001.AT2" ] && [ -f "$tmp/rec/synthetic-002.AT2" ] && ok || bad "generated files missing"
out=$("$vida" records inspect "$tmp/rec/synthetic-001.AT2" --json --periods 0.2,0.5)
n=$(json_get '[0]["npts"]' <<<"$out")
[ "$n" = "2401" ] && ok || bad "npts $n"
for k in file dt npts duration_s pga_g sa_g; do
  json_get "[0]['$k']" <<<"$out" >/dev/null 2>&1 && ok || bad "inspect JSON lacks $k"
done
expect 0 "Sa\(0.2\)" "$vida" records inspect "$tmp/rec/synthetic-001.AT2" "$tmp/rec/synthetic-002.AT2" --periods 0.2,0.5

# simulate
out=$("$vida" simulate --model "$src/configs/paper.yaml" --record "$tmp/rec/synthetic-001.AT2" \
      --gap 0.064 --cor 0.49 --sa 1.3 --history "$tmp/h.csv")
rc=$?
[ $rc -eq 0 ] && ok || bad "simulate exit $rc"
for k in n_imp e_in e_dam e_imp e_tot o1 max_abs_disp energy_balance_residual t1 sa_target \
         scale_factor duration cpu_seconds integrator; do
  json_get "['$k']" <<<"$out" >/dev/null 2>&1 && ok || bad "simulate JSON lacks $k"
done
python3 - "$out" <<'PY' && ok || bad "simulate numbers"
import json, sys
d = json.loads(sys.argv[1])
assert abs(d["sa_target"] - 1.3) < 1e-9, d["sa_target"]
assert abs(d["energy_balance_residual"]) < 1e-6, d
assert d["n_imp"] > 0 and 0 < d["o1"] < 1, d
assert abs(d["e_tot"] / d["e_in"] - 1) < 1e-4, d
PY
head -1 "$tmp/h.csv" | grep -q "t_s,disp_m,vel_ms" && ok || bad "history header"
[ "$(wc -l < "$tmp/h.csv")" -gt 2400 ] && ok || bad "history rows"
expect 0 '"integrator": "exact"' "$vida" simulate --model "$src/configs/paper.yaml" \
  --harmonic 2.0,4.4,2.0 --gap 0.03 --cor 0.5 --scale 1
expect 0 '"integrator": "newmark"' "$vida" simulate --model "$src/configs/paper.yaml" \
  --harmonic 2.0,4.4,0.5 --gap 0.03 --cor 0.5 --scale 1 --integrator newmark --dt 1e-4 --no-decay

# target spectrum from the hazard grid
if [ -f "$shared/hazard/AllegatoB.txt" ]; then
  out=$("$vida" records spectrum --site 37.1567,15.1878 --tr 2475 --hazard "$shared/hazard/AllegatoB.txt" --json --periods 0.3 "$tmp/rec/synthetic-001.AT2")
  python3 - "$out" <<'PY' && ok || bad "records spectrum JSON"
import json, sys
d = json.loads(sys.argv[1])
t = d["target"]
assert abs(t["ag_g"] - 0.551) < 0.002 and abs(t["f0"] - 2.339) < 0.003 and abs(t["tc_star_s"] - 0.547) < 0.002, t
assert abs(d["target_g"][0] - 0.551 * 2.339) < 0.01, d["target_g"]   # on the plateau
assert len(d["mean_g"]) == 1
PY
  # The site's hazard curve (vida records hazard): at each of the grid's return periods, the
  # Sa(T) that `vida records spectrum` gives for that return period at the same site.
  hz=$("$vida" records hazard --site 37.1567,15.1878 --hazard "$shared/hazard/AllegatoB.txt" --period 0.2296 --json)
  specs=""
  for tr in 30 50 72 101 140 201 475 975 2475; do
    specs="$specs $("$vida" records spectrum --site 37.1567,15.1878 --tr $tr --hazard "$shared/hazard/AllegatoB.txt" --json --periods 0.2296 | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_g"][0])')"
  done
  python3 - "$hz" $specs <<'PY' && ok || bad "records hazard against records spectrum"
import json, sys
h = json.loads(sys.argv[1])
spec = [float(x) for x in sys.argv[2:]]
pts = h["points"]
assert [round(p["return_period_years"]) for p in pts] == [30, 50, 72, 101, 140, 201, 475, 975, 2475], pts
for p, s in zip(pts, spec):
    assert abs(p["sa_g"] / s - 1) < 1e-12, (p, s)
PY
  "$vida" records hazard --site 48.9,2.35 --hazard "$shared/hazard/AllegatoB.txt" --period 0.23 > "$tmp/paris.out" 2>&1
  [ $? -eq 2 ] && grep -q "outside the grid" "$tmp/paris.out" && ok || bad "a site outside the NTC grid: $(cat "$tmp/paris.out")"
elif in_ci; then
  bad "$shared/hazard/AllegatoB.txt is absent and CI is set: the hazard grid's spectrum not checked"
else
  echo "SKIP: $shared/hazard/AllegatoB.txt is absent: the hazard grid's spectrum not checked"
fi
expect 0 "mean" "$vida" records spectrum "$tmp/rec/synthetic-001.AT2" "$tmp/rec/synthetic-002.AT2" --csv "$tmp/spec.csv"
head -1 "$tmp/spec.csv" | grep -q "mean_plus_sd_g" && ok || bad "spectrum csv header"
expect 2 "needs --hazard" "$vida" records spectrum --site 37.1,15.2

# record selection (Eq. 19)
"$vida" records generate --out "$tmp/pool" --count 6 --duration 8 --seed 20 > /dev/null
out=$("$vida" records select "$tmp"/pool/*.AT2 --count 3 --json --write "$tmp/chosen.yaml")
python3 - "$out" <<'PY' && ok || bad "records select JSON"
import json, sys
d = json.loads(sys.argv[1])
assert len(d["chosen"]) == 3 and d["exhaustive"] and d["evaluated"] == 20, d
PY
grep -q "^files:" "$tmp/chosen.yaml" && [ "$(grep -c '  - ' "$tmp/chosen.yaml")" -eq 3 ] && ok || bad "select --write"
expect 2 "count must be in 1..6" "$vida" records select "$tmp"/pool/*.AT2 --count 9
# scale factors within bounds, mean + sd, the search with its optimality bound
out=$("$vida" records select "$tmp"/pool/*.AT2 --count 3 --json --scale --scale-min 0.8 --scale-max 1.25 \
  --plus-sigma 1.2 --exhaustive-limit 0 --write "$tmp/scaled.yaml")
python3 - "$out" <<'PY' && ok || bad "records select --scale --plus-sigma JSON"
import json, sys
d = json.loads(sys.argv[1])
assert not d["exhaustive"] and len(d["records"]) == 3, d
assert all(0.8 <= r["scale"] <= 1.25 for r in d["records"]), d
assert 0 < d["lower_bound_g2"] <= d["misfit_g2"] and 0 <= d["optimality_gap"] < 1, d
assert abs(d["mean_misfit_g2"] + d["sigma_misfit_g2"] - d["misfit_g2"]) < 1e-12 * d["misfit_g2"], d
PY
[ "$(grep -c 'scale: ' "$tmp/scaled.yaml")" -eq 3 ] && ok || bad "select --scale --write lacks scale factors"
{ sed -n '/^campaign:/,/^records:/p' "$src/configs/demo.yaml" | sed '$d'; echo "records:"; sed -n '/^files:/,$p' "$tmp/scaled.yaml" | sed 's/^/  /';
  sed -n '/^intensity:/,/^integrator:/p' "$src/configs/demo.yaml"; } > "$tmp/scaled-campaign.yaml"
expect 0 "is valid: 45 jobs, 3 records" "$vida" check "$tmp/scaled-campaign.yaml"

# configs/paper-nodal.yaml: the paper's campaign under the nodal-velocity law and nothing else
# changed; it validates (with the real records of ../shared: skipped locally without them, a
# failure in CI), and a misspelled law in it is refused.
python3 - "$src/configs/paper.yaml" "$src/configs/paper-nodal.yaml" <<'PY' && ok || bad "paper-nodal.yaml is not paper.yaml with impact_law: nodal_velocity"
import sys, yaml
a, b = (yaml.safe_load(open(f)) for f in sys.argv[1:])
assert b["integrator"].pop("impact_law") == "nodal_velocity", b["integrator"]
del a["campaign"]["name"], b["campaign"]["name"]
assert a == b, [k for k in set(a) | set(b) if a.get(k) != b.get(k)]
PY
if [ -d "$shared/records" ]; then
  expect 0 "campaign 'paper-nodal' is valid: 180 jobs, 12 records" "$vida" check "$src/configs/paper-nodal.yaml" \
    --records "$shared/records"
  sed 's/impact_law: nodal_velocity/impact_law: nodal/' "$src/configs/paper-nodal.yaml" > "$tmp/nodal-typo.yaml"
  expect 2 "nodal-typo.yaml:[0-9]+: integrator.impact_law: .*nodal_velocity" \
    "$vida" check "$tmp/nodal-typo.yaml" --records "$shared/records"
elif in_ci; then
  bad "$shared/records is absent and CI is set: configs/paper-nodal.yaml not checked"
else
  echo "SKIP: $shared/records is absent: configs/paper-nodal.yaml not checked"
fi
expect 2 "scale-min, --scale-max" "$vida" records select "$tmp"/pool/*.AT2 --count 3 --scale --scale-min 2 --scale-max 1
expect 2 "--plus-sigma: must be > 0" "$vida" records select "$tmp"/pool/*.AT2 --count 3 --plus-sigma -1

# dispersion
out=$("$vida" dispersion "$src/configs/paper.yaml" --json --fmax 90)
python3 - "$out" <<'PY' && ok || bad "dispersion JSON"
import json, sys
d = json.loads(sys.argv[1])
e = d["ppr_r"]["band_edges_hz"]
paper = [5.25, 11.94, 21.01, 32.79, 47.27, 64.30, 84.03]
assert len(e) == 7 and all(abs(a / b - 1) < 0.005 for a, b in zip(e, paper)), e
assert abs(d["ppr_f"]["rack_frequency_hz"] - 4.45) < 0.01
assert len(d["ppr_f"]["band_edges_hz"]) > len(e), d["ppr_f"]
PY
expect 0 "PPR_r bandgaps" "$vida" dispersion "$src/configs/paper.yaml" --fmax 50 --csv "$tmp/mu.csv"
[ "$(wc -l < "$tmp/mu.csv")" -gt 2000 ] && ok || bad "dispersion csv rows"
expect 0 "40-span FRF" "$vida" frf "$src/configs/paper.yaml" --spans 40 --fmax 30 --df 0.5 --csv "$tmp/frf.csv"
[ "$(wc -l < "$tmp/frf.csv")" -eq 61 ] && ok || bad "frf csv rows"
expect 2 "damping: must be internal or external" "$vida" dispersion "$src/configs/paper.yaml" --damping viscous

# bad inputs: exit 2 and a message naming the fault
printf 'PEER\nx\nUNITS OF G\nNPTS=   3, DT= .01 SEC\n1 nan 3\n' > "$tmp/nan.AT2"
printf 'PEER\nx\nUNITS OF G\nNPTS=   4, DT= .01 SEC\n1 2 3\n' > "$tmp/short.AT2"
printf 'PEER\nx\nUNITS OF G\nNPTS=   2, DT= .01 SEC\n1 2 3\n' > "$tmp/long.AT2"
printf 'PEER\nx\nUNITS OF G\nNPTS=   3, DT= 0 SEC\n1 2 3\n' > "$tmp/dt.AT2"
printf 'PEER\nx\nIN FURLONGS\nNPTS=   3, DT= .01 SEC\n1 2 3\n' > "$tmp/units.AT2"
: > "$tmp/empty.AT2"
expect 2 "nan.AT2:5: value is NaN" "$vida" records inspect "$tmp/nan.AT2"
expect 2 "short.AT2:5: has 3 values, fewer than NPTS = 4" "$vida" records inspect "$tmp/short.AT2"
expect 2 "long.AT2:5: has more values than NPTS = 2" "$vida" records inspect "$tmp/long.AT2"
expect 2 "dt.AT2:4: DT must be > 0" "$vida" records inspect "$tmp/dt.AT2"
expect 2 "units.AT2:3: cannot tell the units" "$vida" records inspect "$tmp/units.AT2"
expect 2 "empty.AT2: is empty" "$vida" records inspect "$tmp/empty.AT2"
expect 2 "missing.AT2: no such file" "$vida" records inspect "$tmp/missing.AT2"
printf '0.1\n0.2\n' > "$tmp/plain.txt"
expect 2 "unknown units 'parsecs'" "$vida" records inspect "$tmp/plain.txt" --format text --record-dt 0.01 --units parsecs
# Record options out of range are usage errors naming the option (time column -100000000 crashed).
printf '0.0 0.1\n0.01 0.2\n0.02 -0.1\n' > "$tmp/two.txt"
expect 2 "--time-column: Value -100000000 not in range 1 to 10000" "$vida" records inspect "$tmp/two.txt" --format text --units g --column 2 --time-column -100000000
expect 2 "--time-column: Value 0 not in range 1 to 10000" "$vida" records inspect "$tmp/two.txt" --format text --units g --column 2 --time-column 0
expect 2 "--column: Value -1 not in range 0 to 10000" "$vida" records inspect "$tmp/two.txt" --format text --units g --record-dt 0.01 --column -1
expect 2 "--header-lines: must be >= 0, not -3" "$vida" records inspect "$tmp/two.txt" --format text --units g --record-dt 0.01 --header-lines -3
expect 2 "--fixed-width: must be >= 0, not -2" "$vida" records inspect "$tmp/two.txt" --format text --units g --record-dt 0.01 --fixed-width -2
expect 2 "--record-dt: must be > 0, not -0.01" "$vida" records inspect "$tmp/two.txt" --format text --units g --record-dt -0.01
expect 2 "two.txt: time_column and column are the same column" "$vida" records inspect "$tmp/two.txt" --format text --units g --column 2 --time-column 2
expect 0 "two.txt +0.01 +3 " "$vida" records inspect "$tmp/two.txt" --format text --units g --column 2 --time-column 1
chmod 000 "$tmp/plain.txt"
if [ "$(id -u)" -ne 0 ]; then
  expect 2 "cannot be opened" "$vida" records inspect "$tmp/plain.txt" --format text --record-dt 0.01 --units g
fi
chmod 644 "$tmp/plain.txt"
sed 's/node: 5,/node: 12,/' "$src/configs/paper.yaml" > "$tmp/badnode.yaml"
expect 2 "badnode.yaml:[0-9]+: model.bumper.node: 12 does not exist" "$vida" model info "$tmp/badnode.yaml"
expect 2 "cor: must be in \[0, 1\]" "$vida" simulate --model "$src/configs/paper.yaml" \
  --record "$tmp/rec/synthetic-001.AT2" --gap 0.05 --cor 1.5 --sa 1
expect 2 "gap: must be > 0" "$vida" simulate --model "$src/configs/paper.yaml" \
  --record "$tmp/rec/synthetic-001.AT2" --gap -0.05 --cor 0.5 --sa 1
expect 2 "sa: must be > 0" "$vida" simulate --model "$src/configs/paper.yaml" \
  --record "$tmp/rec/synthetic-001.AT2" --gap 0.05 --cor 0.5 --sa -1
expect 2 "nan.AT2:5" "$vida" simulate --model "$src/configs/paper.yaml" --record "$tmp/nan.AT2" \
  --gap 0.05 --cor 0.5 --sa 1
expect 2 "required|Expected" "$vida" simulate --model "$src/configs/paper.yaml"
expect 2 "" "$vida" no-such-command

# bifurcation and lyapunov (PHYSICS.md par. 10)
bif="$tmp/bif.yaml"
sed -e 's/points: 200/points: 6/' -e 's/transient_periods: 100/transient_periods: 30/' \
    -e 's/kept_periods: 100/kept_periods: 12/' -e 's/frequency: \[3.5, 5.5\]/frequency: [3.9, 4.1]/' \
    "$src/configs/bifurcation.yaml" > "$bif"
expect 0 "6 jobs: 6 done, 0 failed" "$vida" run "$bif" --db "$tmp/bif.db"
rows=$(python3 -c "import sqlite3; print(sqlite3.connect('$tmp/bif.db').execute('select count(*), count(distinct point) from bifurcation').fetchone())")
[ "$rows" = "(72, 6)" ] && ok || bad "bifurcation view rows: $rows"
expect 0 "6 points \(frequency sweep\)" "$vida" bifurcation --db "$tmp/bif.db" --csv "$tmp/db.csv" --svg "$tmp/bif.svg"
grep -q "<svg" "$tmp/bif.svg" && grep -q "excitation frequency, Hz" "$tmp/bif.svg" && ok || bad "no SVG diagram"
# The same sweep computed here equals what the campaign's workers stored.
expect 0 "6 points" "$vida" bifurcation "$src/configs/bifurcation.yaml" --gap 0.02 --cor 0.6 --amplitude 1 \
  --frequency 3.9:4.1 --points 6 --transient 30 --keep 12 --csv "$tmp/direct.csv"
python3 - "$tmp/db.csv" "$tmp/direct.csv" <<'PY' && ok || bad "campaign and direct bifurcation samples differ"
import csv, sys
a, b = (list(csv.DictReader(open(f))) for f in sys.argv[1:3])
assert len(a) == len(b) == 72, (len(a), len(b))
for x, y in zip(a, b):
    assert abs(float(x["disp_m"]) - float(y["disp_m"])) <= 1e-12 * max(1, abs(float(x["disp_m"]))), (x, y)
    assert x["orbit_period"] == y["orbit_period"]
PY
out=$("$vida" lyapunov "$src/configs/bifurcation.yaml" --gap 0.02 --cor 0.6 --amplitude 1 --frequency 4.0 \
  --transient 100 --periods 300 --json)
python3 -c "
import json, sys
d = json.loads(sys.argv[1])
assert set(['lle_variational', 'lle_twin', 'n_imp']) <= d.keys(), d.keys()
assert d['lle_variational'] > 0.5 and d['lle_twin'] > 0.5, d
assert abs(d['lle_twin'] - d['lle_variational']) < 0.1 * d['lle_variational'], d
assert d['n_imp'] > 0
" "$out" && ok || bad "lyapunov --json: $out"
expect 0 "non-positive" "$vida" lyapunov "$src/configs/bifurcation.yaml" --gap 1 --cor 0.6 --amplitude 0.5 \
  --frequency 4.0 --transient 50 --periods 100 --history "$tmp/lle.csv"
head -1 "$tmp/lle.csv" | grep -q "t_s,lle_variational,lle_twin" && [ "$(wc -l < "$tmp/lle.csv")" -eq 101 ] && ok || bad "lyapunov --history"
expect 2 "--gap: must be > 0" "$vida" lyapunov "$src/configs/bifurcation.yaml" --gap -1 --cor 0.6 --amplitude 1 --frequency 4
expect 2 "--frequency: must be > 0" "$vida" lyapunov "$src/configs/bifurcation.yaml" --gap 0.02 --cor 0.6 --amplitude 1 --frequency 0
expect 2 "give either --db FILE or MODEL" "$vida" bifurcation
expect 2 "sweep one of --amplitude and --frequency" "$vida" bifurcation "$src/configs/bifurcation.yaml" \
  --gap 0.02 --cor 0.6 --amplitude 1 --frequency 4
python3 - "$bif" "$tmp/bench.yaml" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
text = re.sub(r"design:\n(  .*\n)+", "design: {type: benchmark, jobs: 3}\nrecords: {synthetic: {count: 1, duration: 2}}\n", text)
open(sys.argv[2], "w").write(text)
PY
expect 0 "3 jobs: 3 done" "$vida" run --allow-test-jobs "$tmp/bench.yaml" --db "$tmp/bench.db"
expect 2 "holds no stroboscopic samples" "$vida" bifurcation --db "$tmp/bench.db"
{ cat "$bif"; printf 'records:\n  synthetic: {count: 1}\n'; } > "$tmp/bif-records.yaml"
expect 2 "bif-records.yaml:[0-9]+: records: a bifurcation design runs no records" "$vida" run "$tmp/bif-records.yaml" --db "$tmp/x.db"
sed 's/cor: 0.6/cor: 1.6/' "$bif" > "$tmp/bif-cor.yaml"
expect 2 "bif-cor.yaml:[0-9]+: design.cor: must be in \[0, 1\]" "$vida" run "$tmp/bif-cor.yaml" --db "$tmp/y.db"
sed 's/frequency: \[3.9, 4.1\]/frequency: [-1, 4.1]/' "$bif" > "$tmp/bif-f.yaml"
expect 2 "bif-f.yaml:[0-9]+: design.frequency: must be > 0" "$vida" run "$tmp/bif-f.yaml" --db "$tmp/z.db"
[ ! -e "$tmp/x.db" ] && [ ! -e "$tmp/y.db" ] && [ ! -e "$tmp/z.db" ] && ok || bad "a bad bifurcation config left a database"

# report
expect 0 "wrote .*bif.html: campaign 'bifurcation', 6 of 6 jobs done" "$vida" report --db "$tmp/bif.db" -o "$tmp/bif.html"
grep -q "Plotly" "$tmp/bif.html" && ! grep -qE "<script[^>]+src=" "$tmp/bif.html" && ok || bad "report is not self-contained"
"$vida" report --db "$tmp/bif.db" -o "$tmp/bif.json" --json --no-waves > /dev/null
python3 - "$tmp/bif.json" <<'PY' && ok || bad "report --json sections"
import json, sys
d = json.load(open(sys.argv[1]))
for k in ("campaign", "status", "design", "surfaces", "fronts", "ida", "fragility", "spectra", "waves", "bifurcation"):
    assert k in d, k
assert len(d["bifurcation"]["points"]) == 6 and "empty" not in d["bifurcation"], d["bifurcation"].keys()
assert "empty" in d["design"] and "empty" in d["ida"]
assert d["status"]["jobs"] == {"total": 6, "pending": 0, "leased": 0, "done": 6, "failed": 0}, d["status"]["jobs"]
PY
expect 2 "missing.db: database error while opening" "$vida" report --db "$tmp/missing.db" -o "$tmp/r.html"
expect 2 "would show the campaign to other machines" "$vida" run "$bif" --db "$tmp/http.db" --http 0.0.0.0:9
[ ! -e "$tmp/http.db" ] && ok || bad "a bad --http left a database"
expect 2 "--http: expected HOST:PORT" "$vida" run "$bif" --db "$tmp/http.db" --http 8080

# vida keys: a secret is never written through a planted symbolic link; a new folder is 0700
# whatever the umask.
mkdir -m 700 "$tmp/k"
ln -s "$tmp/stolen" "$tmp/k/w1.key"
expect 2 "w1.key: is a symbolic link" "$vida" keys generate --dir "$tmp/k" --name w1
[ ! -e "$tmp/stolen" ] && ok || bad "the secret was written through the link"
(umask 000 && "$vida" keys generate --dir "$tmp/k0/keys" --name w1 > /dev/null) && ok || bad "keys generate under umask 000"
# a relative folder that does not exist yet is made (it has no parent path to make first)
expect 0 "wrote fresh/a.key" bash -c 'cd "$1" && exec "$0" keys generate --dir fresh --name a' "$vida" "$tmp"
[ "$(stat -c %a "$tmp/k0/keys")" = 700 ] && [ "$(stat -c %a "$tmp/k0/keys/w1.key")" = 600 ] && ok || bad "keys folder $(stat -c %a "$tmp/k0/keys")"
# Malformed, infinite or out-of-range input is a keyed error (exit 2),
# never an abort; `vida check` names misspellings and counts the IDA jobs.
# edit_demo OUT FROM TO: configs/demo.yaml with the first FROM replaced by TO.
edit_demo() {
  python3 - "$src/configs/demo.yaml" "$@" <<'PY'
import sys
text = open(sys.argv[1]).read()
assert sys.argv[3] in text, sys.argv[3]
open(sys.argv[2], "w").write(text.replace(sys.argv[3], sys.argv[4].replace("\\n", "\n"), 1))
PY
}
pick='    pick: 3 '
edit_demo "$tmp/d-abc.yaml" "$pick" '    designs: [[abc, 0.5]]\n    pick: 3 '
expect 2 "d-abc.yaml:[0-9]+: stages.ida.designs\[0\]\[0\]: must be a number, not 'abc'" "$vida" check "$tmp/d-abc.yaml"
edit_demo "$tmp/d-nest.yaml" "$pick" '    designs: [[[1], 0.5]]\n    pick: 3 '
expect 2 "stages.ida.designs\[0\]\[0\]: must be a number" "$vida" check "$tmp/d-nest.yaml"
edit_demo "$tmp/d-recmap.yaml" "$pick" '    records: [{a: 1}]\n    pick: 3 '
expect 2 "stages.ida.records\[0\]: must be a name" "$vida" check "$tmp/d-recmap.yaml"
edit_demo "$tmp/d-tcol.yaml" "  synthetic:" '  format: {time_column: 0}\n  synthetic:'
expect 2 "records.format.time_column: must be in 1..1000" "$vida" check "$tmp/d-tcol.yaml"
edit_demo "$tmp/d-gapinf.yaml" "gap: [0.040, 0.080]" "gap: [0.04, .inf]"
expect 2 "d-gapinf.yaml:[0-9]+: design.factors.gap\[1\]: must be finite" "$vida" check "$tmp/d-gapinf.yaml"
edit_demo "$tmp/d-desinf.yaml" "$pick" '    designs: [[.inf, 0.5]]\n    pick: 3 '
expect 2 "stages.ida.designs\[0\]\[0\]: must be finite" "$vida" check "$tmp/d-desinf.yaml"
edit_demo "$tmp/d-lvlinf.yaml" "sa_levels: [0.6, 1.3, 2.0, 2.7, 3.4]" "sa_levels: [.inf]"
expect 2 "stages.pareto.sa_levels\[0\]: must be finite" "$vida" check "$tmp/d-lvlinf.yaml"
edit_demo "$tmp/d-sa300.yaml" "sa: {from: 0.25, to: 4.0, count: 12}" "sa: [1.0e300]"
expect 2 "stages.ida.sa: Sa must be at most 20 g" "$vida" check "$tmp/d-sa300.yaml"
edit_demo "$tmp/d-norec.yaml" "$pick" '    records: [no-such-record]\n    pick: 3 '
expect 2 "stages.ida.records\[0\]: no record named 'no-such-record' in the campaign" "$vida" check "$tmp/d-norec.yaml"
edit_demo "$tmp/d-recods.yaml" "$pick" '    recods: [synthetic-1]\n    pick: 3 '
expect 2 'stages.ida.recods: unknown key, did you mean `records`\?' "$vida" check "$tmp/d-recods.yaml"
expect 0 "IDA stage: at most 144 jobs \(3 design\(s\) x 4 record\(s\) x 12 Sa levels\), an upper bound: designs picked from the Pareto front; at most 204 jobs in all$" \
  "$vida" check "$src/configs/demo.yaml"
edit_demo "$tmp/d-fixed.yaml" "$pick" '    designs: [[0.05, 0.5], [0.07, 0.3]]\n    records: [synthetic-1, synthetic-3, synthetic-4]\n    pick: 3 '
expect 0 "IDA stage: 72 jobs \(2 design\(s\) x 3 record\(s\) x 12 Sa levels\); 132 jobs in all$" "$vida" check "$tmp/d-fixed.yaml"
edit_demo "$tmp/d-hunt.yaml" "sa: {from: 0.25, to: 4.0, count: 12}" "hunt_fill: {budget: 10, target: 500}"
expect 0 "IDA stage: at most 120 jobs \(3 design\(s\) x 4 record\(s\) x 10 runs of hunt-and-fill budget\).*hunt-and-fill may stop" \
  "$vida" check "$tmp/d-hunt.yaml"
# numeric CLI options: finite and in range
expect 2 "--gap: must be a finite number, not 'inf'" "$vida" simulate --model "$src/configs/paper.yaml" \
  --record "$tmp/rec/synthetic-001.AT2" --gap inf --cor 0.5 --sa 1
expect 2 "--sa: must be > 0 and <= 20 g, got 1e300" "$vida" simulate --model "$src/configs/paper.yaml" \
  --record "$tmp/rec/synthetic-001.AT2" --gap 0.05 --cor 0.5 --sa 1e300
expect 2 "--cor: must be a finite number, not 'nan'" "$vida" lyapunov "$src/configs/bifurcation.yaml" --gap 0.02 --cor nan \
  --amplitude 1 --frequency 4
expect 2 "--fmax: must be > 0 and <= 10000 Hz" "$vida" dispersion "$src/configs/paper.yaml" --fmax 1e300
# the worker's endpoint needs its transport (HOST:PORT is taken as tcp://HOST:PORT)
expect 2 "--connect: 'rack-01' names no transport: give tcp://HOST:PORT" \
  "$vida" worker --connect rack-01
expect 2 "--connect: 'tcp://127.0.0.1:port'" "$vida" worker --connect tcp://127.0.0.1:port
# ... and so does the scheduler's; a tcp port is in 1..65535 (libzmq would bind 70000 as 4464)
expect 2 "--bind: 'tcp://127.0.0.1:70000': the port must be in 1..65535, not '70000'" \
  "$vida" scheduler "$src/configs/demo.yaml" --db "$tmp/bind.db" --bind 127.0.0.1:70000
expect 2 "--bind: 'tcp://127.0.0.1:70000': the port must be in 1..65535, not '70000'" \
  "$vida" scheduler "$src/configs/demo.yaml" --db "$tmp/bind.db" --bind tcp://127.0.0.1:70000
expect 2 "--connect: 'tcp://127.0.0.1:0': the port must be in 1..65535" "$vida" worker --connect tcp://127.0.0.1:0
expect 2 "--connect: 'tcp://127.0.0.1:65536': the port must be in 1..65535" "$vida" worker --connect tcp://127.0.0.1:65536
[ ! -e "$tmp/bind.db" ] && ok || bad "a refused --bind made its database"
# local workers and threads are bounded (each is sockets and file descriptors), and a worker
# that cannot make its sockets ends the run with exit 1, not an abort
expect 2 "--workers: must be in \[1, 256\], got 100000" "$vida" run "$src/configs/demo.yaml" --db "$tmp/many.db" --workers 100000
expect 2 "--workers: must be in \[1, 256\], got -1" "$vida" run "$src/configs/demo.yaml" --db "$tmp/many.db" --workers -1
expect 2 "--threads: must be in \[0, 512\], got 100000" "$vida" worker --connect tcp://127.0.0.1:5555 --threads 100000
expect 1 "vida: error: a local worker failed: Too many open files" \
  bash -c 'ulimit -n 64 && exec "$0" run "$1" --db "$2" --workers 200' "$vida" "$src/configs/demo.yaml" "$tmp/fds.db"
# `vida status`: the campaign's impact demand (docs/demands.md). A small grid campaign under each
# impact law; the numbers printed are the database's own, and only the nodal-velocity law warns.
model=$(python3 -c "import sys; print(open(sys.argv[1]).read().split('model:')[1].split('records:')[0])" "$src/configs/demo.yaml")
for law in mass_impulse nodal_velocity; do
  printf 'campaign: {name: %s}\nmodel:%s\nrecords:\n  synthetic: {count: 2, seed: 1, duration: 6, dt: 0.005, target: {ntc: {ag: 0.551, f0: 2.339, tc_star: 0.547, soil: A}}}\nintensity: {measure: sa_t1}\ndesign:\n  type: grid\n  factors: {gap: [0.04, 0.06], cor: [0.9], sa: [2.0]}\nintegrator: {type: exact, impact_law: %s}\n' \
    "$law" "$model" "$law" > "$tmp/$law.yaml"
  "$vida" run "$tmp/$law.yaml" --db "$tmp/$law.db" > /dev/null 2>&1 || bad "run $law.yaml"
  "$vida" status --db "$tmp/$law.db" > "$tmp/$law.status" 2>&1 || bad "status $law.db"
  "$vida" status --db "$tmp/$law.db" --json > "$tmp/$law.status.json" 2>&1 || bad "status --json $law.db"
  /usr/bin/python3 - "$tmp/$law.db" "$tmp/$law.status" "$tmp/$law.status.json" "$law" <<'PY' && ok || bad "status demand lines of $law.db"
import json, re, sqlite3, sys
db, text, js, law = sys.argv[1:5]
text, js = open(text).read(), json.load(open(js))
n, imp, all_, gain, e, sig, f = sqlite3.connect(db).execute(
    "SELECT count(*), sum(n_imp), sum(n_imp_all), sum(n_energy_gain), sum(e_gain_j),"
    " max(max_bending_stress_pa), max(max_support_force_n) FROM results").fetchone()
assert n == 4 and 0 < imp < all_ and sig > 1e6 and f > 1e3, (n, imp, all_, sig, f)
assert f"impacts over 4 result(s): n_imp {imp} (approach >= count_speed), n_imp_all {all_} (every rebound)\n" in text, text
assert f"largest bending stress {sig / 1e6:.4g} MPa, largest support force {f / 1e3:.4g} kN\n" in text, text
d = js["demands"]
assert (d["results"], d["measured_results"], d["n_imp"], d["n_imp_all"], d["n_energy_gain"]) == (4, 4, imp, all_, gain), d
assert d["max_bending_stress_pa"] == sig and d["max_support_force_n"] == f and d["impact_law"] == law, d
warning = re.search(r"WARNING: the impact law (\S+) added energy in (\d+) impact\(s\) \(([0-9.e+-]+) J in all\); "
                    r"mass_impulse never does", text)
if law == "mass_impulse":
    assert gain == 0 and warning is None and "WARNING" not in text, (gain, text)
else:
    assert gain > 0 and warning and warning.group(1) == law and int(warning.group(2)) == gain, (gain, text)
    assert abs(float(warning.group(3)) / e - 1) < 1e-3 and d["e_gain_j"] == e, (e, text)
PY
done
# ... and with one result of an older engine among current ones (its measures NULL): the peaks
# are over the others and say so; the report's Demands section names what is missing.
cp "$tmp/mass_impulse.db" "$tmp/mixed.db"
/usr/bin/python3 -c "import sqlite3; c = sqlite3.connect('$tmp/mixed.db'); c.execute('UPDATE results SET n_episodes = NULL, max_impact_speed_ms = NULL, impulse_sum_ns = NULL, max_bending_stress_pa = NULL, max_support_force_n = NULL, n_energy_gain = NULL, e_gain_j = NULL WHERE job_seq = (SELECT min(job_seq) FROM results)'); c.commit()"
expect 0 "largest bending stress [0-9.]+ MPa, largest support force [0-9.]+ kN \(over 3 of 4 results; the other 1: n/a — results of an older vida-engine\)" \
  "$vida" status --db "$tmp/mixed.db"
"$vida" report --db "$tmp/mixed.db" -o "$tmp/mixed.json" --json --no-waves > /dev/null
/usr/bin/python3 - "$tmp/mixed.json" <<'PY' && ok || bad "report --json: demands of a mixed database"
import json, sys
d = json.load(open(sys.argv[1]))["demands"]
assert d["missing"] == "1 of 4 results have no demand measures (results of an older vida-engine)", d
values = [v for p in d["points"] for v in p["max_bending_stress_mpa"]]
assert values.count(None) == 1 and all(v > 1 for v in values if v is not None), values
assert d["energy_gain"]["n_energy_gain"] == 0 and d["energy_gain"]["impact_law"] == "mass_impulse", d["energy_gain"]
PY

# ... on the same campaign as vida-engine 0.1 stored it (schema version 1): read-only it has no
# measures, "n/a" and null, never 0; migrated (any command that writes: here `vida fragility`,
# which then refuses the EDP-less runs), n_imp_all is the old n_imp and the rest stays n/a.
/usr/bin/python3 "$src/tests/v1_database.py" "$tmp/nodal_velocity.db" "$tmp/v1.db"
for mode in read-only migrated; do
  if [ "$mode" = migrated ]; then "$vida" fragility --db "$tmp/v1.db" > /dev/null 2>&1; fi
  "$vida" status --db "$tmp/v1.db" > "$tmp/v1.status" 2>&1 || bad "status v1.db ($mode)"
  "$vida" status --db "$tmp/v1.db" --json > "$tmp/v1.status.json" 2>&1 || bad "status --json v1.db ($mode)"
  /usr/bin/python3 - "$tmp/v1.db" "$tmp/v1.status" "$tmp/v1.status.json" "$mode" <<'PY' && ok || bad "status of a schema-version-1 database ($mode)"
import json, sqlite3, sys
db, text, js, mode = sys.argv[1:5]
text, js = open(text).read(), json.load(open(js))
c = sqlite3.connect(db)
assert c.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()[0] == ("1" if mode == "read-only" else "6")
imp = c.execute("SELECT sum(n_imp) FROM results").fetchone()[0]
old = "n/a — results of vida-engine 0.1.0"
all_ = f"{imp} (every rebound)" if mode == "migrated" else old
assert (f"impacts over 4 result(s): n_imp {imp} (counted by vida-engine 0.1.0: every rebound above v_min), "
        f"n_imp_all {all_}\n") in text, text
assert f"largest bending stress and support force: {old}\n" in text and "MPa" not in text and "WARNING" not in text, text
d = js["demands"]
assert d["measured_results"] == 0 and d["n_imp"] == imp and d["n_imp_all"] == (imp if mode == "migrated" else None), d
for k in ("n_energy_gain", "e_gain_j", "max_bending_stress_pa", "max_support_force_n"):
    assert d[k] is None, (k, d)
PY
done

# A hand-edited database that `vida status` reads: the typed read names the column at fault
# (exit 2), never reads it as 0.
"$vida" run --allow-test-jobs "$tmp/bench.yaml" --db "$tmp/edited.db" > /dev/null 2>&1
python3 -c "import sqlite3; c = sqlite3.connect('$tmp/edited.db'); c.execute(\"UPDATE workers SET threads = 'many'\"); c.commit()"
expect 2 "edited.db: reading the workers: column 'threads' holds 'many', not an integer" "$vida" status --db "$tmp/edited.db" --json
# ... and a table the report reads gone is an error naming the database, not an empty plot.
python3 -c "import sqlite3; c = sqlite3.connect('$tmp/edited.db'); c.executescript('UPDATE workers SET threads = 1; DROP TABLE fragility_surface')"
expect 2 "edited.db: database error while preparing .*no such table: fragility_surface" "$vida" report --db "$tmp/edited.db" -o "$tmp/edited.html"
# execution.job_timeout_s: a job running past it is FAILED with the reason, once on each of the
# two workers (a failure is retried on another worker before it is final), never twice on one.
sed 's/design: {type: benchmark, jobs: 3}/design: {type: benchmark, jobs: 2, work_s: 5}/' "$tmp/bench.yaml" \
  | sed 's/^execution: {\(.*\)}/execution: {\1, job_timeout_s: 0.2}/' > "$tmp/timeout.yaml"
grep -q "job_timeout_s: 0.2" "$tmp/timeout.yaml" && grep -q "work_s: 5" "$tmp/timeout.yaml" && ok || bad "timeout.yaml not made"
start=$(date +%s)
"$vida" run --allow-test-jobs --workers 2 "$tmp/timeout.yaml" --db "$tmp/timeout.db" > "$tmp/timeout.out" 2>&1
[ $(( $(date +%s) - start )) -lt 5 ] && ok || bad "timed-out jobs were not stopped at their limit"
rows=$(python3 -c "import sqlite3; print(sqlite3.connect('$tmp/timeout.db').execute(\"SELECT status, attempts, error FROM jobs\").fetchall())")
python3 - "$rows" <<'PY' && ok || bad "timed-out jobs: $rows"
import ast, sys
rows = ast.literal_eval(sys.argv[1])
assert len(rows) == 2, rows
for status, attempts, error in rows:
    assert status == "failed" and attempts == 2, rows
    assert error.startswith("time limit of 0.2 s exceeded"), rows
    assert error.endswith("(attempt 2 of 3, on 2 workers)"), rows
PY

echo "cli_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
