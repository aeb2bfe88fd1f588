%YAML:1.0
---
# hypotrack calibration: x_cam = R X_world + t, metres, world Y up; OpenCV pixel convention (pixel centres at integers)
cameras:
   -
      name: cam1
      image_width: 80
      image_height: 60
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 9.9507594420295291e+01, 0., 3.9500000000000000e+01, 0.,
             9.9507594420295291e+01, 2.9500000000000000e+01, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 5
         cols: 1
         dt: d
         data: [ 0., 0., 0., 0., 0. ]
      rotation: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 9.3937271284737878e-01, 0., -3.4289780745545145e-01,
             5.1251147585314946e-02, -9.8876704920531389e-01,
             1.4040314197696771e-01, -3.3904605325669868e-01,
             -1.4946478650778011e-01, -9.2882078538609358e-01 ]
      translation: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ -1.0408100296039247e-01, 8.4834363668979074e-01,
             5.0927431365146916e+00 ]
      orthographic: 0
   -
      name: cam2
      image_width: 80
      image_height: 60
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 9.9507594420295305e+01, 0., 3.9500000000000000e+01, 0.,
             9.9507594420295305e+01, 2.9500000000000000e+01, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 5
         cols: 1
         dt: d
         data: [ 0., 0., 0., 0., 0. ]
      rotation: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ -9.3937271284737900e-01, 0., 3.4289780745545140e-01,
             -5.1251147585314925e-02, -9.8876704920531411e-01,
             -1.4040314197696771e-01, 3.3904605325669857e-01,
             -1.4946478650778008e-01, 9.2882078538609358e-01 ]
      translation: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ 1.0408100296039269e-01, 1.0303137568003056e+00,
             3.8889408034759034e+00 ]
      orthographic: 0
