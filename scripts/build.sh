#!/usr/bin/env bash
# Configures and builds vida (Release) into build/. Arguments starting with -D go to cmake's
# configure step; `--target T` builds T alone (scripts/demo.sh: `--target vida`).
# Tests and benchmarks are built when GoogleTest is installed (scripts/setup.sh --test).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
configure=() targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --target) targets+=(--target "${2:?--target needs a name}"); shift 2 ;;
    *) configure+=("$1"); shift ;;
  esac
done
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "${configure[@]}" >/dev/null
cmake --build build -j "$jobs" "${targets[@]}"
