#!/usr/bin/env bash
# Installs the Debian 12 packages vida builds and tests with. Safe to re-run.
set -euo pipefail
packages=(
  build-essential cmake ninja-build git pkg-config
  libeigen3-dev            # engine: linear algebra
  libcli11-dev             # cli: subcommands
  nlohmann-json3-dev       # cli/proto: JSON
  libyaml-cpp-dev          # config: YAML
  libsqlite3-dev sqlite3   # store
  libzmq3-dev cppzmq-dev   # transport
  liblbfgspp-dev           # surrogate: likelihood optimisation
  libssl-dev               # proto: SHA-256 content hashes
  libcpp-httplib-dev       # cli: the live status page
  chromium                 # report: the browser tests (playwright-core drives it)
  slurmctld slurmd slurm-client munge   # deploy: the one-node Slurm test
  systemd                  # deploy: systemd-analyze verify
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-zmq    # tests: multi-process campaigns, raw protocol peers
  clang libclang-rt-14-dev # fuzzing: libFuzzer, ASan, UBSan
  clang-format             # the source format (scripts/format.sh, ctest clang_format)
  iproute2 e2fsprogs       # fault injection: network namespaces, a loop-mounted ext4, chattr
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# npm (plotly.js and playwright-core for the report): Debian's, unless a node with its own npm
# is installed already.
command -v npm > /dev/null || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# The report's front end from the npm registry, pinned by report/package-lock.json.
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ ! -f "$root/report/node_modules/plotly.js-dist-min/plotly.min.js" ] || [ ! -d "$root/report/node_modules/playwright-core" ]; then
  (cd "$root/report" && npm ci --no-audit --no-fund --loglevel=error)
fi
