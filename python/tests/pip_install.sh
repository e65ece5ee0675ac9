#!/usr/bin/env bash
# `pip install` of the module, offline, as docs/python.md describes it: a venv that sees
# Debian's numpy and setuptools, pip without build isolation or index, the project's CMake in
# a build folder of its own; then the test suite against the installed module.
# Usage: pip_install.sh PYTHON SOURCE_DIR WORK_DIR ENDO_CLI [ENDO_TWIN TWIN_FIRMWARE]
# (CTest label `slow`: minutes). Without the twin, the device tests skip.
set -euo pipefail
python=$1 source=$2 work=$3 cli=$4
export ENDO_TWIN=${5:-} ENDO_TWIN_FIRMWARE=${6:-}
rm -rf "$work/venv"
mkdir -p "$work"
"$python" -m venv --system-site-packages "$work/venv"
ENDO_CMAKE_BUILD_DIR="$work/cmake" "$work/venv/bin/pip" install --no-build-isolation --no-index \
  "$source/python"
cd "$work"
ENDO_CLI="$cli" "$work/venv/bin/python" -c 'import endo, sys; print(endo.__file__); assert "site-packages" in endo.__file__'
ENDO_CLI="$cli" "$work/venv/bin/python" -m pytest -q -p no:cacheprovider "$source/python/tests"
