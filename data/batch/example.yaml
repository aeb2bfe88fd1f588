# An example `hypotrack batch` manifest (docs/batch.md). Relative paths are relative to this
# file's folder. Try it:
#   hypotrack batch data/batch/example.yaml --out out/batch-example
defaults:                      # track options for every sequence (`hypotrack track`'s names)
  optimizer: c2f
  hypotheses: 1024
  seed: 1
sequences:
  - name: pose2sim_cam01       # outputs in <out>/pose2sim_cam01/
    videos: [../frames/pose2sim_cam01_f030.jpg]   # one view; a still image is a one-frame video
    calib: ../calib/pose2sim.yaml
    init: ../mocap/cmu_02_01_walk_iclone.bvh:0     # FILE.bvh:FRAME, or a pose .json
    frames: "0:1"              # A:B[:STEP], half-open; leave out for every frame
  - name: pose2sim_cam01_apf
    videos: [../frames/pose2sim_cam01_f030.jpg]
    calib: ../calib/pose2sim.yaml
    init: ../mocap/cmu_02_01_walk_iclone.bvh:0
    skeleton: ../mocap/cmu_02_01_walk_iclone.bvh
    options: {optimizer: apf, seed: 2}             # overrides the defaults for this sequence
