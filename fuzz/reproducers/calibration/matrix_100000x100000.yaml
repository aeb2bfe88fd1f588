%YAML:1.0
---
# hypotrack calibration: x_cam = R X_world + t, metres, world Y up; OpenCV pixel convention (pixel centres at integers)
cameras:
   -
      name: cam01
      image_width: 1080
      image_height: 1920
      camera_matrix: !!opencv-matrix
         rows: 100000
         cols: 100000
         dt: d
         data: [ 1.6812448730468750e+03, 0., 5.3297369384374997e+02, 0.,
             1.6810754394531250e+03, 9.4813739014062503e+02, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 5
         cols: 1
         dt: d
         data: [ -4.6183000000000002e-02, 1.3998300000000000e-01,
             6.0800000000000003e-04, 6.8999999999999997e-04, 0. ]
      rotation: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 5.5363804773362646e-01, 2.1444790943316261e-01,
             -8.0467198673835116e-01, 4.3453007438387531e-01,
             -8.9869212798210629e-01, 5.9464893499756019e-02,
             -7.1040025799378959e-01, -3.8257620579792939e-01,
             -5.9073422128705011e-01 ]
      translation: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ 3.2110488999999953e-01, 9.5633206000000059e-01,
             2.8907130499999996e+00 ]
      orthographic: 0
   -
      name: cam02
      image_width: 1080
      image_height: 1920
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 1.6737296142656251e+03, 0., 5.3449456787500003e+02, 0.,
             1.6737972412187501e+03, 9.6322589110937497e+02, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 5
         cols: 1
         dt: d
         data: [ -4.7847000000000001e-02, 1.3678599999999999e-01,
             9.7199999999999999e-04, 2.9100000000000003e-04, 0. ]
      rotation: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ -1.9668322170919261e-01, -4.3011131806342306e-02,
             -9.7952322730950603e-01, 3.1478107085300017e-01,
             -9.4891988340518463e-01, -2.1539087978127178e-02,
             -9.2856264609919092e-01, -3.1257174763408851e-01,
             2.0017570994064315e-01 ]
      translation: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ -1.1152829000000020e-01, 7.7661847999999978e-01,
             3.0675519599999994e+00 ]
      orthographic: 0
   -
      name: cam03
      image_width: 1088
      image_height: 1920
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 1.6815983886718750e+03, 0., 5.1320837403124995e+02, 0.,
             1.6815098877031251e+03, 9.5500512695312500e+02, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 5
         cols: 1
         dt: d
         data: [ -4.6705000000000003e-02, 1.3762199999999999e-01,
             -5.4199999999999995e-04, -5.1699999999999999e-04, 0. ]
      rotation: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ -7.4064113014786304e-01, -4.4654154988568895e-02,
             6.7041533602353776e-01, -2.5251118212268814e-01,
             -9.0614679250151386e-01, -3.3931709851143849e-01,
             6.2264662468875454e-01, -4.2059956833248818e-01,
             6.5985391101532920e-01 ]
      translation: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ -7.9348038999999959e-01, 3.2283594000000082e-01,
             4.3535148700000006e+00 ]
      orthographic: 0
   -
      name: cam04
      image_width: 1088
      image_height: 1920
      camera_matrix: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 1.6752349853593751e+03, 0., 5.4010620117187500e+02, 0.,
             1.6752042236406251e+03, 9.6403027343750000e+02, 0., 0., 1. ]
      distortion_coefficients: !!opencv-matrix
         rows: 5
         cols: 1
         dt: d
         data: [ -4.7633000000000002e-02, 1.3466700000000001e-01,
             2.7700000000000001e-04, 1.9900000000000001e-04, 0. ]
      rotation: !!opencv-matrix
         rows: 3
         cols: 3
         dt: d
         data: [ 2.5863314476433608e-01, -4.0904308378315923e-01,
             8.7509579592092301e-01, -4.9590579729377593e-01,
             -8.3365240760316339e-01, -2.4310718522469382e-01,
             8.2896702988703641e-01, -3.7108950255512818e-01,
             -4.1845698040975848e-01 ]
      translation: !!opencv-matrix
         rows: 3
         cols: 1
         dt: d
         data: [ 5.0302172000000067e-01, 4.8949340000000341e-02,
             4.4065644600000011e+00 ]
      orthographic: 0
