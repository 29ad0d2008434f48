#!/usr/bin/env bash
# Configures and builds the libFuzzer targets with clang (ASan + UBSan) into build-fuzz/.
# Used by scripts/fuzz_ci.sh and scripts/fuzz.sh. Extra arguments go to cmake's configure step.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-fuzz -G Ninja -DVIDA_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" > /dev/null
cmake --build build-fuzz --parallel "$(nproc 2>/dev/null || echo 2)" --target fuzz_decode fuzz_campaign fuzz_records
