#!/usr/bin/env bash
# Installs what is missing, builds Gridlight and runs the demo on the embedded virtual rig.
# Output (frames, ground truth, scan, poses, timing report) goes to demo-output/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build --target gridlight
build/bin/gridlight demo --out demo-output "$@"
