#!/usr/bin/env bash
# Accuracy rows of `hypotrack init` for docs/init.md: per motion and start frame, a clip is
# synthesised (640x480, 4 cameras on a ring, the moving street video behind the person, no empty
# frame, FRAMES frames at 30 frames/s from the start) and init runs on its first frame with all
# four views and with camera 1 alone, once per SEED. Each row: the found
# pose's MPJPE against the true markers (root-aligned too: one view cannot place the depth), the
# height it found against the truth's (stature_m of the markers: ankle-knee-hip, hips to neck,
# neck to head top), and init's time. The motions: data/mocap's four (the 3dsMax walk is the one
# the tracker was tuned on, reported apart) and, with BANDAI=1, ../shared/data/mocap/bandai's;
# MOTIONS (e.g. "salsa jumps") picks some of them. KEYPOINTS=none runs init without keypoints
# (the visual hull and the pose library, docs/init.md) with the clip's own motion left out of the
# library (--init-poses: data/mocap's other files); EMPTY=N makes each clip open with N empty
# frames and gives them to init (--empty-frames N), which then starts on frame N.
# Usage: [SEEDS="1 2"] [FRAMES=20] [STARTS="..."] [BANDAI=1] [MOTIONS=...] [KEYPOINTS=none] [EMPTY=N] scripts/init-table.sh [OUT]
# (default OUT /tmp/hypotrack-init); HYPOTRACK names another binary (default build/hypotrack).
set -euo pipefail
cd "$(dirname "$0")/.."
hypotrack=${HYPOTRACK:-./build/hypotrack}
out=${1:-/tmp/hypotrack-init}
background=../shared/data/video/opencv/vtest.avi
[[ -e $background ]] || { echo "init-table: no background $background" >&2; exit 1; }
read -r -a seeds <<< "${SEEDS:-1}"   # init draws no random numbers: seeds matter only to show it
count=${FRAMES:-20}
row() {  # name synth-dir init-dir views seed
  python3 - "$@" <<'PY'
import json, math, sys
name, synth, init, views, seed = sys.argv[1:]
r = json.load(open(init + '/init.json'))
truth = next(json.loads(l) for l in open(synth + '/markers.jsonl') if json.loads(l)['frame'] == r['frame'])['markers']
est = r['markers']
def stature(m):
    d = lambda a, b: math.dist(m[a], m[b])
    legs = 0.5 * (d('left_ankle', 'left_knee') + d('left_knee', 'left_hip') + d('right_ankle', 'right_knee') + d('right_knee', 'right_hip'))
    hips = [(a + b) / 2 for a, b in zip(m['left_hip'], m['right_hip'])]
    return legs + math.dist(hips, m['neck']) + d('neck', 'head_top')
names = list(truth)
mpjpe = sum(math.dist(truth[k], est[k]) for k in names) / len(names) * 1000
shift = [truth['pelvis'][a] - est['pelvis'][a] for a in range(3)]
root = sum(math.dist(truth[k], [est[k][a] + shift[a] for a in range(3)]) for k in names) / len(names) * 1000
print('| %s | %s | %s | %.1f | %.1f | %.3f | %.3f | %+.1f | %.1f |' % (name, views, seed, mpjpe, root, stature(truth), r['height_m'],
      (r['height_m'] - stature(truth)) * 100, r['ms']['total'] / 1000))
PY
}
echo "| motion | views | seed | MPJPE mm | root-aligned mm | true height m | found m | error cm | time s |"
echo "|---|---|---|---|---|---|---|---|---|"
empty=${EMPTY:-0}
clip() {  # name bvh step start...
  local name=$1 bvh=$2 step=$3 start seed; shift 3
  [[ -z ${MOTIONS:-} || " $MOTIONS " == *" $name "* ]] || return 0
  local args=(--frame "$empty")
  (( empty > 0 )) && args+=(--empty-frames "$empty")
  if [[ ${KEYPOINTS:-detect} == none ]]; then
    args+=(--keypoints none --init-poses)
    local m; for m in data/mocap/*.bvh; do [[ $m -ef $bvh ]] || args+=("$m"); done
  fi
  for start in ${STARTS:-$*}; do
    local d="$out/$name@$start"; rm -rf "$d"; mkdir -p "$d"
    "$hypotrack" synth --bvh "$bvh" --frames "$start:$((start + count * step)):$step" --cameras 4 --size 640x480 \
      --empty-frames "$empty" --noise 2 --background "$background" --out "$d/synth" > /dev/null 2>&1
    for seed in "${seeds[@]}"; do
      "$hypotrack" init --video "$d"/synth/cam{1,2,3,4}.mp4 --calib "$d/synth/calib.yaml" --seed "$seed" "${args[@]}" --out "$d/init4-$seed" \
        > /dev/null 2> "$d/init4-$seed.err" && row "$name@$start" "$d/synth" "$d/init4-$seed" 4 "$seed" || echo "| $name@$start | 4 | $seed | failed: $(tail -1 "$d/init4-$seed.err") |"
      "$hypotrack" init --video "$d/synth/cam1.mp4" --calib "$d/synth/calib.yaml" --cameras cam1 --seed "$seed" "${args[@]}" --out "$d/init1-$seed" \
        > /dev/null 2> "$d/init1-$seed.err" && row "$name@$start" "$d/synth" "$d/init1-$seed" 1 "$seed" || echo "| $name@$start | 1 | $seed | failed: $(tail -1 "$d/init1-$seed.err") |"
    done
  done
}
clip walk data/mocap/cmu_131_01_start_walk_stop.bvh 4 500 600 700
clip salsa data/mocap/cmu_60_12_salsa_lead_scaled.bvh 2 400 800 1200
clip jumps data/mocap/cmu_01_01_forward_jumps.bvh 4 300 1200 2000
clip walk_iclone data/mocap/cmu_02_01_walk_iclone.bvh 2 40 70
if [[ ${BANDAI:-0} == 1 ]]; then
  b=../shared/data/mocap/bandai
  clip bandai_bye $b/dataset-1_bye_normal_001.bvh 1 0 60
  clip bandai_kick $b/dataset-1_kick_normal_001.bvh 1 0 150 300
  clip bandai_punch $b/dataset-1_punch_normal_001.bvh 1 0 100
  clip bandai_dance $b/dataset-1_dance-short_normal_001.bvh 1 0 600 1200
fi
