#!/usr/bin/env bash
# Installs every Debian package the ENDO toolkit's build and tests need.
# Idempotent: when everything is already installed it only checks (about a second) and exits.
# Run as root (or with sudo available). Usage: scripts/bootstrap.sh
set -euo pipefail

packages=(
  # host build
  build-essential cmake pkg-config ninja-build
  libgtest-dev libgmock-dev libbenchmark-dev
  libeigen3-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libcairo2-dev libceres-dev libqhull-dev
  # endo serve: HTTP server, the page's 3D view, the browser its test loads the page in
  libcpp-httplib-dev libjs-three chromium
  # firmware: avr-gcc 5.4, avr-libc and Debian's Arduino AVR core (Wire, EEPROM)
  gcc-avr binutils-avr avr-libc arduino-core-avr
  # digital twin
  simavr libsimavr-dev libelf-dev
  # fuzzing (libFuzzer with ASan/UBSan) and static checks
  clang-14 libclang-rt-14-dev clang-format clang-tidy cppcheck
  # Python bindings (python/, Debian's /usr/bin/python3), their tests and examples
  pybind11-dev python3-pybind11 python3-numpy python3-pytest python3-matplotlib python3-venv python3-setuptools
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "bootstrap: all ${#packages[@]} packages present"
  exit 0
fi

echo "bootstrap: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "bootstrap: done"
