#!/usr/bin/env bash
# Runs a benchmark or check sketch (bench/avr, tests/avr) in simavr (atmega328p at
# 16 MHz), prints its report, fails unless it printed "done", and checks every "pose compute"
# figure against a cycle budget (PoseBenchmark; the others print none).
# Usage: scripts/avr-bench.sh SKETCH.elf MAX_CYCLES
set -euo pipefail
elf=$1 max_cycles=$2
# The sketch ends by sleeping with interrupts off, which makes simavr exit; the timeout only
# guards against a hang. simavr colours UART lines and adds ".." at line ends: strip both.
out=$(timeout 120 simavr -m atmega328p -f 16000000 "$elf" 2>&1 | sed -e 's/\x1b\[[0-9;]*m//g' -e 's/\.\.$//' | grep -v -E '^(Loaded|avr_gdb_init)')
echo "$out"
grep -q '^done' <<<"$out" || { echo "benchmark did not finish"; exit 1; }
status=0
while read -r cycles; do
  if [ "$cycles" -gt "$max_cycles" ]; then
    echo "over budget: $cycles cycles > $max_cycles ($((max_cycles / 16)) us at 16 MHz)"
    status=1
  fi
done < <(grep '^pose compute' <<<"$out" | sed -E 's/.*: ([0-9]+) cycles.*/\1/')
exit $status
