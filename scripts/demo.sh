#!/usr/bin/env bash
# The main job: installs what the binary needs (setup.sh --run-only), builds it, synthesises a
# short 4-view sequence from the committed CMU walk (the MakeHuman mesh, not the tracker's own
# body), tracks it from the true first pose and skeleton with track's defaults, and prints the
# error against the ground truth. Outputs in out/demo/.
cd "$(dirname "$0")/.."
bash scripts/setup.sh --run-only
bash scripts/build.sh hypotrack   # the binary only: scripts/test.sh builds the tests
out=out/demo
rm -rf "$out/synth" "$out/track"
mkdir -p "$out"
empty=5
./build/hypotrack synth --bvh data/mocap/cmu_131_01_start_walk_stop.bvh --frames 600:660:4 --cameras 4 \
  --size 640x480 --empty-frames "$empty" --noise 2 --background data/frames/pose2sim_cam01_f030.jpg --out "$out/synth"
./build/hypotrack track --video "$out"/synth/cam{1,2,3,4}.mp4 --calib "$out/synth/calib.yaml" \
  --init-bvh "$out/synth/truth.bvh:$empty" --frames "$empty:" --empty-frames "$empty" \
  --out "$out/track"
./build/hypotrack eval --truth "$out/synth" --estimate "$out/track"
echo "demo: tracked motion in $out/track (motion.bvh, frames.jsonl, overlay_cam<K>.mp4), error plot $out/track/eval.png"
