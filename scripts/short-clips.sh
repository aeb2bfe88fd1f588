#!/usr/bin/env bash
# Three short held-out clips in one batch manifest, each given only its videos and calibration
# (docs/init.md): 12 frames at 30 frames/s of the salsa, the forward jumps and the CC_Base walk,
# 2 cameras at right angles, 640x480, the moving street video behind the person
# (../shared/data/video/opencv/vtest.avi), no empty frame. `batch` finds each first pose and
# skeleton itself; prints each sequence's outcome and MPJPE against synth's ground truth.
# Usage: scripts/short-clips.sh [OUT] (default /tmp/hypotrack-short-clips); HYPOTRACK names
# another binary (default build/hypotrack).
set -euo pipefail
cd "$(dirname "$0")/.."
hypotrack=${HYPOTRACK:-./build/hypotrack}
out=${1:-/tmp/hypotrack-short-clips}
background=../shared/data/video/opencv/vtest.avi
[[ -e $background ]] || { echo "short-clips: no background $background" >&2; exit 1; }
rm -rf "$out"; mkdir -p "$out"
manifest="$out/manifest.yaml"
echo "sequences:" > "$manifest"
clip() {  # name bvh frames
  "$hypotrack" synth --bvh "$2" --frames "$3" --cameras 2 --size 640x480 --empty-frames 0 --noise 2 \
    --background "$background" --out "$out/$1" > /dev/null 2>&1
  echo "  - {name: $1, videos: [$1/cam1.mp4, $1/cam2.mp4], calib: $1/calib.yaml}" >> "$manifest"
}
clip salsa data/mocap/cmu_60_12_salsa_lead_scaled.bvh 800:824:2
clip jumps data/mocap/cmu_01_01_forward_jumps.bvh 1200:1248:4
clip walk_iclone data/mocap/cmu_02_01_walk_iclone.bvh 70:94:2
status=0
"$hypotrack" batch "$manifest" --out "$out/batch" --json > "$out/batch.json" 2> "$out/batch.err" || status=$?
python3 - "$out/batch.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print('| clip | outcome | frames | MPJPE mm | PA-MPJPE mm |')
print('|---|---|---|---|---|')
for q in s['sequences']:
    e = q.get('error') or {}
    outcome = 'failed: ' + q['reason'] if q.get('status') == 'failed' else 'tracked'
    print('| %s | %s | %s | %s | %s |' % (q['name'], outcome, q.get('frames', 0),
          '%.1f' % e['mpjpe_mm'] if e else '-', '%.1f' % e['pa_mpjpe_mm'] if e else '-'))
PY
exit $status
