#!/usr/bin/env bash
# The main job on the embedded default: installs dependencies, builds, and runs hypotrack on the
# committed sample motion (data/mocap/cmu_131_01_start_walk_stop.bvh). Outputs go to out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
mkdir -p out/demo
sample=data/mocap/cmu_131_01_start_walk_stop.bvh
./build/hypotrack bvh info "$sample"
./build/hypotrack info
./build/hypotrack body "$sample" --frame 700
./build/hypotrack render --bvh "$sample" --frame 700 --backend auto --out out/demo
echo "demo: images written to out/demo/"
