#!/usr/bin/env bash
# Installs what building and running need (the light install, no test tools), builds vida and
# its Python module (build/vida-python), and runs the demo campaign embedded: configs/demo.yaml
# (the paper's span, a 15-point CCD over the paper's bounds, 4 records that vida synthesises -
# no external data), then shows the campaign status, the mean O1 and n_imp per design point,
# and writes the HTML report demo/report.html.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh --target vida --target _vida
vida=build/cli/vida
mkdir -p demo
"$vida" model info configs/demo.yaml
echo
"$vida" run configs/demo.yaml --db demo/demo.db
echo
"$vida" status --db demo/demo.db
echo
sqlite3 -header -column demo/demo.db \
  "SELECT design_point AS point, point_kind AS kind, gap, cor, sa, records,
          round(mean_o1, 4) AS mean_o1, round(mean_n_imp, 1) AS mean_n_imp
   FROM design_means WHERE stage = 'campaign' ORDER BY design_point"
echo
"$vida" report --db demo/demo.db -o demo/report.html
echo "open demo/report.html in a browser (it works offline) for the plots"
echo "and from Python: build/vida-python -c \"import vida; print(vida.open('demo/demo.db').results().head())\""
