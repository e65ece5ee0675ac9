#!/usr/bin/env bash
# Static checks over the project's own sources: formatting (clang-format --dry-run -Werror
# with .clang-format, every tracked C++ file except generated ones), cppcheck and clang-tidy
# (checks in .clang-tidy, warnings as errors).
# Usage: scripts/lint.sh BUILD_DIR   (BUILD_DIR has compile_commands.json)
#        scripts/lint.sh --format    (formatting only, no build needed)
set -euo pipefail
cd "$(dirname "$0")/.."
format_only=0
if [ "${1:-}" = "--format" ]; then format_only=1; shift; fi
build=${1:-build}

# Generated files (the firmware header from `endo firmware-config`) open with
# "// clang-format off" and are skipped; everything else must be formatted.
mapfile -t cxx < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.ino' 2>/dev/null)
to_format=()
for f in "${cxx[@]}"; do
  [ -f "$f" ] || continue
  head -n 1 "$f" | grep -q '^// clang-format off' && continue
  to_format+=("$f")
done
echo "clang-format: ${#to_format[@]} files"
# One clang-format run over all files; its messages read "FILE:LINE:COL: error: ...".
mapfile -t unformatted < <(clang-format --dry-run -Werror "${to_format[@]}" 2>&1 |
  sed -nE 's/^([^:]+):[0-9]+:[0-9]+: error: .*/\1/p' | sort -u)
format_status=0
if [ ${#unformatted[@]} -gt 0 ]; then
  printf '  not formatted: %s\n' "${unformatted[@]}"
  echo "lint: ${#unformatted[@]} files need clang-format -i"
  format_status=1
fi
if [ "$format_only" -eq 1 ]; then exit "$format_status"; fi
mapfile -t sources < <(git ls-files 'src/endo/*.cpp' 'host/src/*.cpp' 'tools/*.cpp' 'twin/*.cpp' 2>/dev/null)
[ ${#sources[@]} -gt 0 ] || mapfile -t sources < <(find src/endo host/src tools -name '*.cpp')
echo "cppcheck: ${#sources[@]} files"
cppcheck --quiet --enable=warning,performance,portability --error-exitcode=1 --std=c++17 \
  --inline-suppr -I src -I host/include --suppress=missingIncludeSystem "${sources[@]}"
echo "clang-tidy: ${#sources[@]} files"
log=$(mktemp)
status=0
printf '%s\n' "${sources[@]}" | xargs -P "$(nproc)" -n 4 clang-tidy -p "$build" --quiet >"$log" 2>&1 || status=$?
grep -vE "^[0-9]+ warnings? (and [0-9]+ errors? )?generated|^Suppressed|^Use -header-filter|NOLINT" "$log" || true
rm -f "$log"
[ "$status" -eq 0 ] || { echo "lint: clang-tidy found problems"; exit 1; }
[ "$format_status" -eq 0 ] || exit 1
echo "lint: clean"
