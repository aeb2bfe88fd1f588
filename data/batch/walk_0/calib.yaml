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
         data: [ 9.3937271284737900e-01, 0., -3.4289780745545140e-01,
             5.1251147585314925e-02, -9.8876704920531411e-01,
             1.4040314197696771e-01, -3.3904605325669857e-01,
             -1.4946478650778008e-01, -9.2882078538609358e-01 ]
      translation: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ -1.4990885795690945e-01, 8.7464015606505907e-01,
             4.9187815468013802e+00 ]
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
         data: [ 1.4990885795690922e-01, 1.0040172374250373e+00,
             4.0629023931892156e+00 ]
      orthographic: 0
