#!/usr/bin/env bash
# The silhouette IoU a perfect track can reach (docs/pose2sim.md, "What a perfect track scores"):
# the true poses of a synthetic clip, drawn with the tracker's primitives fitted to the person at
# the first frame (track --fit-shape), scored by `silhouette-iou` against the temporal median and
# MOG2, once on a clip with 40 empty frames first and once on the same clip with none (as the
# Pose2Sim clip has none). The clip: 60 frames (2 s at 30 frames/s) of the committed salsa, which
# dances on one spot as the Pose2Sim athlete stands on one; 4 views of 640x480 with the MakeHuman
# body over a real background; compared at 432x324, where the person is about as tall in pixels
# as the Pose2Sim athlete at silhouette-iou's default comparison size.
# Usage: scripts/iou-ceiling.sh [OUT] (default /tmp/hypotrack-iou-ceiling); HYPOTRACK names
# another binary (default build/hypotrack).
set -euo pipefail
cd "$(dirname "$0")/.."
hypotrack=${HYPOTRACK:-./build/hypotrack}
out=${1:-/tmp/hypotrack-iou-ceiling}
rm -rf "$out"; mkdir -p "$out"
frames=60
for empty in 40 0; do
  "$hypotrack" synth --bvh data/mocap/cmu_60_12_salsa_lead_scaled.bvh --frames 400:520:2 --cameras 4 --size 640x480 \
    --empty-frames "$empty" --noise 2 --background data/frames/pose2sim_cam01_f030.jpg --out "$out/clip_e$empty" > /dev/null 2>&1
  # The truth as a track folder: its tracked frames of truth.bvh and their numbers.
  t="$out/truth_e$empty"; mkdir -p "$t"
  "$hypotrack" bvh convert "$out/clip_e$empty/truth.bvh" "$t/motion.bvh" --start "$empty" --end "$((empty + frames - 1))" > /dev/null 2>&1
  seq "$empty" "$((empty + frames - 1))" | sed 's/.*/{"frame": &}/' > "$t/frames.jsonl"
done
# The body fitted at the first frame with the clean background (40 empty frames), for both clips:
# the same person in the same poses, so only the reference differs between them.
"$hypotrack" track --video "$out"/clip_e40/cam{1,2,3,4}.mp4 --calib "$out/clip_e40/calib.yaml" \
  --init-bvh "$out/clip_e40/truth.bvh:40" --frames 40:41 --empty-frames 40 --no-overlays --out "$out/fit" --json > /dev/null 2>&1
cp "$out/fit/summary.json" "$out/truth_e40/summary.json"
cp "$out/fit/summary.json" "$out/truth_e0/summary.json"
echo "| empty frames | reference | IoU per view: mean (min) | view-frames below 0.7 |"
echo "|---|---|---|---|"
for empty in 40 0; do
  for method in median mog2; do
    j="$out/iou_e${empty}_$method.json"
    "$hypotrack" silhouette-iou --track "$out/truth_e$empty" --video "$out/clip_e$empty"/cam{1,2,3,4}.mp4 \
      --calib "$out/clip_e$empty/calib.yaml" --method "$method" --work-size 432x324 --json > "$j"
    python3 -c "import json; v=json.load(open('$j'))['views']; \
n=sum(len(x['iou']) for x in v); b=sum(y < 0.7 for x in v for y in x['iou']); \
print('| $empty | $method | %s | %d of %d |' % (' / '.join('%.2f (%.2f)' % (x['mean'], x['min']) for x in v), b, n))"
  done
done
