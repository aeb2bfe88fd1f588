%YAML:1.0
---
# hypotrack calibration: x_cam = R X_world + t, metres, world Y up; OpenCV pixel convention (pixel centres at integers)
cameras:
   -
      name: cam01
      image_width: 1080
      image_height: 1920
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 1.6812448730468750e+03, 0., 5.3297369284374997e+02, 0.,
             1.6810754394531250e+03, 9.4813739014062503e+02, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 5
         cols: 1
         dt: d
         data: [ -4.6183000000000002e-02, 1.3998300000000000e-01,
             6.0800000000000003e-04, 6.8999999999999997e-04, 0. ]
       cols: 3
         dt: d
         data: [ 5.5363804773362646e-01, 2.1464790943316261e-01,
             -8.0467198673835116e-01, dt: d
         data: [ 5.0302172000000067e-01, 4.8949340000000341e-02,
             4.4065644600000011e+00 ]
      orthographic: 0
