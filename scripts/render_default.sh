#!/usr/bin/env bash
# Builds Relief and renders the default scene to out/default.exr and out/default.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
mkdir -p out
./build/renderer/relief render scenes/default.json -o out/default.exr --png out/default.png
echo "Relief wrote $(pwd)/out/default.exr (beauty and the AOVs: albedo, N, Z, dicing, Ng, displacement) and $(pwd)/out/default.png (preview)"
