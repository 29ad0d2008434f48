#!/usr/bin/env bash
# Installs what is needed, builds, and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)"
# Fuzz each target for a bounded time (ASan + UBSan); a crash fails the run and is kept.
./scripts/fuzz.sh "${VIDA_FUZZ_SECONDS:-20}"
