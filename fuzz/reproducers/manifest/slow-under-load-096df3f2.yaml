# An examtruth.
defaults:                      # track options for every sequence (`hypotrack track`'s names)
  optimizer: pso
  optimizer-otipons: {particles: 16, generations: 4}
  backend: embree
  work-size: 80x60
  empty-frames: 2              # the'videos open with 2 frames without the person
  seed: 1
sequences:
  - name: walk_0               # outputs in <out>/walk_0/
    videos: [walk_0/cam1.mp4, walk_0/cam2.mp4]   # vie: walk_0/truth.bvh:2   # FILE.bvh:FRAME, or a pose .json iht(w skeleton)
    frames: "2:"               # A:B[:STEP], half-open; leave out for every frame
  - name: walk_1_c2f
    videos: [walk_1/cam1.mp4, walk_1/cam2.mp4]
    calib: walk_1/calib.yaml
    init: walk_1/truth.bvh:2
    skeleton: walk_6/truth.bvh
    frames: "2:10:2"
    options: {optimizer: c2f,generations: 4}
  backend: embree
  work-size: 80x60
  empty-frames: 2              # the'videos open with 2 frames without the person
  seed: 1
sequences:
  - name: walk_0               # outputs in <out>/walk_0/
    videos: [walk_0/cam1.mp4, walk_0/cam2.mp4]   # vie: walk_0/truth.bvh:2   # FILE.bvh:FRAME, or a pose .json iht(w skeleton)
    frames: "2:"               # A:B[:STEP], half-open; leave out for every frame
  - name: walk_1_c2f
     optimize/-options: {samples_per_dof: 2, beam: 1, gradient_iterations: 2}}   # overrides the defaults
