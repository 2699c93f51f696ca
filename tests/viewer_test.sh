#!/usr/bin/env bash
# The default pack's viewer in headless Chromium (tools/viewer_test.mjs): from
# file://, as a user double-clicks it, and served by `worldsmith view`.
set -euo pipefail
bin=$1 src=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$bin" build -q -o "$dir/pack"
node "$src/tools/viewer_test.mjs" "$dir/pack"
node "$src/tools/viewer_test.mjs" "$dir/pack" --view "$bin"
