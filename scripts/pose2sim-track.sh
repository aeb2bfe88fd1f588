#!/usr/bin/env bash
# Tracks all 100 frames of the 4-camera Pose2Sim clip with plain `track`: init finds the athlete's
# skeleton and first pose on the first frame (docs/init.md). Leaves the `hypotrack track` outputs
# in OUT (motion.bvh, frames.jsonl, markers.trc, overlay_cam<K>.mp4, keypoints/, skeleton.bvh,
# init.json, summary.json), then scores the model's
# silhouette against an independent foreground (OUT/silhouette_iou.json), with track's defaults at
# a working size of half the input. Then leave-one-camera-out (LOO=0 skips it): for each camera K,
# a track of the other three (OUT/without_cam<K>/, started by init on those three) projected into
# K against K's MoveNet keypoints (the 4-camera track's OUT/keypoints/), `hypotrack reproject`
# (OUT/reproject_cam<K>.json). START=given starts every track from the hand-made skeleton and first
# pose of data/pose2sim/ (docs/pose2sim.md) instead.
# Run after scripts/setup.sh and scripts/build.sh.
# The clip: $POSE2SIM_DIR, default ../shared/data/video/pose2sim_single beside the checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/pose2sim-track.sh OUT}
clip=${POSE2SIM_DIR:-../shared/data/video/pose2sim_single}
hypotrack=${HYPOTRACK:-./build/hypotrack}
videos=("$clip"/cam0{1,2,3,4}.mp4)
start=()
[[ ${START:-init} == given ]] && start=(--skeleton data/pose2sim/athlete.bvh --init data/pose2sim/first_pose.json)
"$hypotrack" track --video "${videos[@]}" --calib data/calib/pose2sim.yaml "${start[@]}" \
  --work-size 180x320 --out "$out"
"$hypotrack" silhouette-iou --track "$out" --video "${videos[@]}" --calib data/calib/pose2sim.yaml \
  --method median --json > "$out/silhouette_iou.json"
"$hypotrack" silhouette-iou --track "$out" --video "${videos[@]}" --calib data/calib/pose2sim.yaml --method mog2
echo "pose2sim-track: outputs in $out; silhouette IoU (median) in $out/silhouette_iou.json"
[[ ${LOO:-1} == 1 ]] || exit 0
for k in 1 2 3 4; do
  others=() kept=()
  for j in 1 2 3 4; do (( j == k )) || { others+=("$j"); kept+=("${videos[j - 1]}"); }; done
  "$hypotrack" track --video "${kept[@]}" --calib data/calib/pose2sim.yaml --cameras "$(IFS=,; echo "${others[*]}")" \
    "${start[@]}" --work-size 180x320 --no-overlays --out "$out/without_cam$k"
  "$hypotrack" reproject --track "$out/without_cam$k" --keypoints "$out/keypoints" --calib data/calib/pose2sim.yaml \
    --camera "$k" --json > "$out/reproject_cam$k.json"
  python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['cameras'][0]; \
print('pose2sim-track: cam%s left out: median %.2f %%, p90 %.2f %% of the athlete\'s image height over %d keypoints' % (sys.argv[2], c['median_pct'], c['p90_pct'], c['count']))" \
    "$out/reproject_cam$k.json" "$k"
done
