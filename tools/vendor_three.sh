#!/usr/bin/env bash
# Rebuild src/reactionless/animate/assets/three.module.min.js: three.js (MIT, from the npm
# registry) plus its OrbitControls, bundled and minified into ONE ES module with esbuild, so that
# `reactionless animate` can inline it in a self-contained, offline HTML page.
# Usage: tools/vendor_three.sh [THREE_VERSION]   (needs node + npm; runs in a scratch directory)
set -euo pipefail
version=${1:-0.187.0}
here=$(cd "$(dirname "$0")/.." && pwd)
assets=$here/src/reactionless/animate/assets
work=$(mktemp -d)
cd "$work"
npm install --no-save --silent "three@$version" esbuild >/dev/null
printf 'export * from "three";\nexport { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";\n' >entry.js
./node_modules/.bin/esbuild entry.js --bundle --minify --format=esm --legal-comments=none \
  --outfile="$assets/three.module.min.js"
cp node_modules/three/LICENSE "$assets/LICENSE-three.txt"
printf '%s\n' "$version" >"$assets/THREE_VERSION"
echo "wrote $assets/three.module.min.js (three $version) and $assets/LICENSE-three.txt"
