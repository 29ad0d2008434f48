#!/usr/bin/env bash
# Formats every tracked C++ file with .clang-format (Debian 12's clang-format 14), or, with
# --check, changes nothing and fails naming the files that differ (CI runs this as the ctest
# `clang_format`). Without clang-format: an error in CI, a skip (exit 77) elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
format=$(command -v clang-format || command -v clang-format-14 || true)
if [ -z "$format" ]; then
  echo "clang-format is not installed (apt-get install clang-format)" >&2
  [ -n "${CI:-}" ] && exit 1 || exit 77
fi
mapfile -t files < <(git ls-files '*.cc' '*.h')
if [ "${1:-}" != "--check" ]; then
  "$format" -i "${files[@]}"
  exit 0
fi
differ=()
for f in "${files[@]}"; do
  "$format" "$f" | cmp -s - "$f" || differ+=("$f")
done
if [ ${#differ[@]} -gt 0 ]; then
  echo "${#differ[@]} file(s) differ from .clang-format (fix: scripts/format.sh):" >&2
  printf '  %s\n' "${differ[@]}" >&2
  exit 1
fi
echo "${#files[@]} C++ files match .clang-format"
