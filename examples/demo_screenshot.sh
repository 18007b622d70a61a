#!/bin/sh
# Screenshot of the demo page in headless Chromium, to look at:
#   examples/demo_screenshot.sh [DEMO_DIR] [OUT.png]      (defaults: cfsrad-demo, DEMO_DIR/page.png)
# Chromium: `apt-get update && apt-get install -y chromium`.
set -e
DIR=${1:-cfsrad-demo}
OUT=${2:-$DIR/page.png}
[ -f "$DIR/index.html" ] || { echo "demo_screenshot: no $DIR/index.html (run \`cfsrad demo\` first)" >&2; exit 1; }
U=$(mktemp -d)
trap 'rm -rf "$U"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-background-networking --no-first-run \
  --disable-component-update --disable-sync --user-data-dir="$U" \
  --window-size=1400,4200 --screenshot="$(readlink -f "$OUT")" "file://$(readlink -f "$DIR")/index.html" 2>/dev/null
echo "wrote $OUT"
