#!/usr/bin/env bash
# Installs what building and testing need (setup.sh --test), builds everything with the tests
# and benchmarks, and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh --test
./scripts/build.sh -DVIDA_BUILD_TESTS=ON -DVIDA_BUILD_BENCH=ON
ctest --test-dir build --output-on-failure -j "$(nproc 2>/dev/null || echo 2)"
# What was skipped and why (on a clone without ../shared: the checks of the real records).
/usr/bin/python3 scripts/skipped_tests.py build
# The readers and decoders under ASan + UBSan: the seed corpora and kept crash inputs replayed,
# then a fixed-seed, fixed-count libFuzzer pass per target. Deterministic: the same code gives
# the same verdict; crash inputs go to build-fuzz/crashes/, never into the tree.
./scripts/fuzz_ci.sh ${VIDA_FUZZ_RUNS:+"$VIDA_FUZZ_RUNS"}
