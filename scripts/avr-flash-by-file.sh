#!/usr/bin/env bash
# Where an AVR image's flash goes, by source file: disassembles the ELF with line information
# and adds up the instruction bytes each file contributed (after LTO and inlining, so a
# function inlined into another counts for the file it was written in). Code without line
# information is either our flash data (strings, tables, the generated robot: symbols in
# namespace endo) or avr-libc/libgcc (the float library) and the interrupt vectors.
# Usage: scripts/avr-flash-by-file.sh FIRMWARE.elf [ROWS]
set -euo pipefail
elf=$1
rows=${2:-25}
here=$(cd "$(dirname "$0")/.." && pwd)
arduino=/usr/share/arduino/hardware/arduino/avr
avr-objdump -d -l "$elf" | awk -v here="$here/" -v arduino="$arduino/" '
  /^\/.*:[0-9]+/ { file = $0; sub(/:[0-9]+.*$/, "", file); sub(here, "", file); sub(arduino, "arduino:", file); next }
  /^[0-9a-f]+ <.*>:$/ { file = ($0 ~ /<_ZN4endo|<_ZL|<kEndo/) ? "(flash data of src/: strings, tables, robot)" : "(libc, libm, libgcc, vectors)"; next }
  /^ +[0-9a-f]+:\t/ { n = split($0, parts, "\t"); bytes[file] += split(parts[2], b, " "); total += split(parts[2], b, " ") }
  END { for (f in bytes) printf "%7d  %s\n", bytes[f], f; printf "%7d  total code\n", total }' |
  sort -rn | head -n "$((rows + 1))"
