#!/usr/bin/env bash
# The page in a real browser: starts `endo serve` (simulated robot) on a free port and runs
# page_check.mjs (headless Chromium over the DevTools protocol) against it.
# Usage: tests/serve/page_check.sh BUILD_DIR [SCREENSHOT.png]; exit 77 (skipped) without
# chromium or node.
set -euo pipefail
build=$1
shot=${2:-$build/serve-page.png}
command -v chromium >/dev/null || { echo "page check skipped: no chromium (apt-get install chromium)"; exit 77; }
command -v node >/dev/null || { echo "page check skipped: no node"; exit 77; }
dir=$(mktemp -d /tmp/endo-page-XXXXXX)
"$build/endo" serve --port 0 >"$dir/out" 2>"$dir/err" &
pid=$!
trap 'kill -TERM $pid 2>/dev/null || true; wait $pid 2>/dev/null || true; rm -rf "$dir"' EXIT
url=""
for _ in $(seq 100); do
  url=$(grep -o 'http://[^ ]*/' "$dir/out" || true)
  [ -n "$url" ] && break
  sleep 0.05
done
[ -n "$url" ] || { echo "endo serve printed no address:"; cat "$dir/err"; exit 1; }
node --experimental-websocket "$(dirname "$0")/page_check.mjs" "$url" "$shot"
