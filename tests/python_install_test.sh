#!/bin/sh
# `cmake --install BUILD --component python --prefix P` puts the module vida under P, and a
# python with PYTHONPATH=P/lib/python3.X/dist-packages imports it from there and runs it.
# Usage: python_install_test.sh BUILD_DIR PYTHON (VIDA_SOURCE_DIR in the environment).
set -eu
build=$1
python=$2
prefix=$(mktemp -d /tmp/vida-pyinstall.XXXXXX)
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --component python --prefix "$prefix" >/dev/null
site=$(ls -d "$prefix"/lib/python3*/dist-packages)
[ -f "$site/vida/__init__.py" ] || { echo "no vida/__init__.py under $site"; exit 1; }
[ ! -e "$site/vida/_build_tree.py" ] || { echo "the build tree's path was installed"; exit 1; }
cd /
PYTHONPATH=$site "$python" - "$site" <<'PY'
import os, sys
import vida
assert vida.__file__.startswith(sys.argv[1]), vida.__file__
info = vida.model_info(os.path.join(os.environ["VIDA_SOURCE_DIR"], "configs", "demo.yaml"))
assert info["t1_s"] > 0 and len(info["modes"]) > 0
print("installed vida at", os.path.dirname(vida.__file__), "T1 =", info["t1_s"])
PY
# vida-python, installed and in the build tree, runs the module's Python whatever python3 comes
# first on PATH (here one that cannot import anything).
shim=$(mktemp -d /tmp/vida-pyshim.XXXXXX)
trap 'rm -rf "$prefix" "$shim"' EXIT
printf '#!/bin/sh\necho "not the python vida is built for" >&2\nexit 1\n' > "$shim/python3"
chmod +x "$shim/python3"
for launcher in "$prefix/bin/vida-python" "$build/vida-python"; do
  PATH="$shim:$PATH" "$launcher" -c "import vida, pandas; print('vida-python:', vida.__file__)" \
    || { echo "$launcher failed with a python3 first on PATH that is not the module's"; exit 1; }
done
