# An example `hypotrack batch` manifest (docs/batch.md). Relative paths are relative to this
# file's folder. Try it:
#   hypotrack batch data/batch/example.yaml --out out/batch-example
# walk_0 and walk_1 are `hypotrack synth` sequences (README.md here): 2 views of 80x60, 2 empty
# frames, then 8 frames of the CMU 131_01 walk; markers.jsonl beside the videos is their ground truth.
defaults:                      # track options for every sequence (`hypotrack track`'s names)
  optimizer: pso
  optimizer-options: {particles: 16, generations: 4}
  backend: embree
  work-size: 80x60
  empty-frames: 2              # the videos open with 2 frames without the person
  seed: 1
  keypoints: none              # 80x60 is too small for the keypoint detector (track's default: detect)
sequences:
  - name: walk_0               # outputs in <out>/walk_0/
    videos: [walk_0/cam1.mp4, walk_0/cam2.mp4]   # view k uses the calibration's camera k
    calib: walk_0/calib.yaml
    init: walk_0/truth.bvh:2   # FILE.bvh:FRAME, or a pose .json (with skeleton)
    frames: "2:"               # A:B[:STEP], half-open; leave out for every frame
  - name: walk_1_c2f
    videos: [walk_1/cam1.mp4, walk_1/cam2.mp4]
    calib: walk_1/calib.yaml
    init: walk_1/truth.bvh:2
    skeleton: walk_1/truth.bvh
    frames: "2:10:2"
    truth: walk_1/truth.bvh    # ground truth (a synth folder or a BVH); without it, markers.jsonl beside the videos
    options: {optimizer: c2f, optimizer-options: {samples_per_dof: 2, beam: 1, gradient_iterations: 2}}   # overrides the defaults
