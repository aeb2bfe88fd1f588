%YAML:1.0
---
# hypot9e-01, -3.825762057979293011e-01 ]
      %YAML:1.0
---
# hypotrack calibratiotranslation: !!n: x_cam = R X_world + t, metres, world Y uppix9e-01,
             -5.9073422128705011e-01 ]
      %YAML:1.0
---
# hypotrack calibratiotranslation: !!n: x_cam = R X_world + t, metres, world Y uppixel convention (pixel centres at integers)
cameras:
   -
      name: cam02opc