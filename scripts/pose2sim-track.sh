#!/usr/bin/env bash
# Tracks all 100 frames of the 4-camera Pose2Sim clip from the committed skeleton and first pose
# (data/pose2sim/, docs/pose2sim.md) and leaves the `hypotrack track` outputs in OUT (motion.bvh,
# frames.jsonl, overlay_cam<K>.mp4, summary.json), then scores the model's silhouette against an
# independent foreground (OUT/silhouette_iou.json), with track's defaults at a working size of
# half the input. Run after
# scripts/setup.sh and scripts/build.sh.
# The clip: $POSE2SIM_DIR, default ../shared/data/video/pose2sim_single beside the checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/pose2sim-track.sh OUT}
clip=${POSE2SIM_DIR:-../shared/data/video/pose2sim_single}
hypotrack=${HYPOTRACK:-./build/hypotrack}
videos=("$clip"/cam0{1,2,3,4}.mp4)
"$hypotrack" track --video "${videos[@]}" --calib data/calib/pose2sim.yaml \
  --skeleton data/pose2sim/athlete.bvh --init data/pose2sim/first_pose.json \
  --work-size 180x320 --out "$out"
"$hypotrack" silhouette-iou --track "$out" --video "${videos[@]}" --calib data/calib/pose2sim.yaml \
  --method median --json > "$out/silhouette_iou.json"
"$hypotrack" silhouette-iou --track "$out" --video "${videos[@]}" --calib data/calib/pose2sim.yaml --method mog2
echo "pose2sim-track: outputs in $out; silhouette IoU (median) in $out/silhouette_iou.json"
