#!/usr/bin/env bash
# coevo dashboard's figures (docs/VIEWING.md, "Performance"): coevo_bench_dashboard (throughput with
# and without open pages, event latency, list and history requests), then the pages timed in
# headless Chromium against the same server. Usage: bench/dashboard_bench.sh [BUILD_DIR] [bench flags]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-build}
shift || true
out=$(mktemp)
trap 'kill "$bench" 2>/dev/null; rm -f "$out"' EXIT
"$build/bench/coevo_bench_dashboard" --hold-s 600 "$@" >"$out" &
bench=$!
until grep -q '^HOLD ' "$out"; do
  kill -0 "$bench" 2>/dev/null || { cat "$out"; exit 1; }
  sleep 0.5
done
sed '/^HOLD /d' "$out"
read -r url long <<<"$(sed -n 's/^HOLD url=\([^ ]*\) long=\([^ ]*\).*/\1 \2/p' "$out")"
node "$here/dashboard_pages.mjs" "$here/../clients/viz" "$url" "$long" 5
