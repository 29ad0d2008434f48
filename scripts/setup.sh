#!/usr/bin/env bash
# Installs the Debian 12 packages vida needs. Safe to re-run.
#   scripts/setup.sh          what building and running need (scripts/demo.sh uses it)
#   scripts/setup.sh --test   that, and the test tools (scripts/test.sh and CI use it)
set -euo pipefail
tests=0
case "${1:-}" in
  "") ;;
  --test) tests=1 ;;
  *) echo "usage: scripts/setup.sh [--test]" >&2; exit 2 ;;
esac
packages=(
  build-essential cmake ninja-build git pkg-config
  libeigen3-dev            # engine: linear algebra
  libcli11-dev             # cli: subcommands
  nlohmann-json3-dev       # cli/proto: JSON
  libyaml-cpp-dev          # config: YAML
  libsqlite3-dev sqlite3   # store (sqlite3: the demo's query)
  libzmq3-dev cppzmq-dev   # transport
  liblbfgspp-dev           # surrogate: likelihood optimisation
  libssl-dev               # proto: SHA-256 content hashes
  libcpp-httplib-dev       # cli: the live status page
  pybind11-dev python3-dev python3-numpy python3-pandas   # the Python module
  python3-matplotlib       # python3 -m vida.figures: the report's figures as PDF, SVG or PNG
)
if [ "$tests" -eq 1 ]; then
  packages+=(
    libgtest-dev libgmock-dev libbenchmark-dev   # the C++ tests and benchmarks
    chromium                 # report: the browser tests (playwright-core drives it)
    slurmctld slurmd slurm-client munge   # deploy: the one- and two-node Slurm tests
    systemd                  # deploy: systemd-analyze verify
    python3 python3-zmq python3-pytest    # tests: multi-process campaigns, raw protocol peers, the Python module
    clang libclang-rt-14-dev # fuzzing: libFuzzer, ASan, UBSan
    clang-format             # the source format (scripts/format.sh, ctest clang_format)
    iproute2 e2fsprogs util-linux   # fault injection and Slurm nodes: network namespaces, unshare, a loop-mounted ext4
  )
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# npm (plotly.js, and playwright-core for the tests): Debian's, unless a node with its own npm
# is installed already.
command -v npm > /dev/null || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# The report's front end from the npm registry, pinned by report/package-lock.json: plotly.js
# (embedded into vida at build time); with --test also playwright-core (a devDependency).
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ ! -f "$root/report/node_modules/plotly.js-dist-min/plotly.min.js" ]; then
  if [ "$tests" -eq 1 ]; then
    (cd "$root/report" && npm ci --no-audit --no-fund --loglevel=error)
  else
    (cd "$root/report" && npm ci --omit=dev --no-audit --no-fund --loglevel=error)
  fi
elif [ "$tests" -eq 1 ] && [ ! -d "$root/report/node_modules/playwright-core" ]; then
  (cd "$root/report" && npm ci --no-audit --no-fund --loglevel=error)
fi
