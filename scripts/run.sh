#!/usr/bin/env bash
# The README's main job on the default ENDO robot, end to end: installs what the build needs,
# builds the `endo` tool, the digital twin and the SerialControl firmware, starts the twin (the
# real firmware in simavr behind a pty), prints the design, and runs the paper's workspace
# exploration (1728 motions) through the robot: every pose sent over the serial protocol, the
# servos read back. Writes out/workspace/workspace.csv, device.csv and workspace.png.
# Usage: scripts/run.sh [extra `endo workspace` options]
#        scripts/run.sh --offline [extra options]   # the exploration in simulation only, no twin
#        scripts/run.sh --serve [extra `endo serve` options]   # the twin and `endo serve` on it:
#                                 open http://127.0.0.1:8080/ (docs/serve.md); Ctrl-C stops both
set -euo pipefail
cd "$(dirname "$0")/.."
offline=0
serve=0
if [ "${1:-}" = "--offline" ]; then
  offline=1
  shift
elif [ "${1:-}" = "--serve" ]; then
  serve=1
  shift
fi
scripts/bootstrap.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
if [ "$offline" = 1 ]; then
  cmake --build build -j"$(nproc)" --target endo
  build/endo design
  echo
  exec build/endo workspace --out out/workspace "$@"
fi

cmake --build build -j"$(nproc)" --target endo endo-twin twin_firmware
elf=build/twin/firmware/SerialControl/SerialControl.elf
[ -f "$elf" ] || { echo "run.sh: the SerialControl firmware was not built ($elf)" >&2; exit 1; }
mkdir -p out
link=$PWD/out/endo-twin.tty
rm -f "$link"
build/endo-twin "$elf" --pty-link "$link" 2>out/endo-twin.log &
twin_pid=$!
stop_twin() {
  if kill -0 "$twin_pid" 2>/dev/null; then
    kill -TERM "$twin_pid" 2>/dev/null || true
    wait "$twin_pid" 2>/dev/null || true
  fi
}
trap stop_twin EXIT
for _ in $(seq 200); do
  [ -e "$link" ] && break
  kill -0 "$twin_pid" 2>/dev/null || { echo "run.sh: endo-twin exited at start-up:" >&2; cat out/endo-twin.log >&2; exit 1; }
  sleep 0.05
done
[ -e "$link" ] || { echo "run.sh: endo-twin did not create $link in 10 s" >&2; cat out/endo-twin.log >&2; exit 1; }
echo "digital twin: $elf on $(readlink "$link") (link $link, log out/endo-twin.log)"
if [ "$serve" = 1 ]; then
  # Not exec: the EXIT trap stops the twin when the server ends (Ctrl-C reaches both).
  build/endo serve --device "$link" "$@" || exit $?
  exit 0
fi
build/endo design
echo
status=0
build/endo workspace --device "$link" --out out/workspace "$@" || status=$?
if ! kill -0 "$twin_pid" 2>/dev/null; then
  echo "run.sh: endo-twin died during the run:" >&2
  cat out/endo-twin.log >&2
  [ "$status" = 0 ] && status=1
fi
exit "$status"
