%YAML:1.0
---
format_version: 1
# omnistereo rig: Kannala-Brandt (OpenCV fisheye) cameras; vehicle frame x forward, y left, z up, metres
cameras:
   -
      name: left
      model: kannala_brandt
      image_size: [ 1024, 1024 ]
      fx: 3.0879409590208576e+02
      fy: 3.0879409590208576e+02
      cx: 5.1150000000000000e+02
      cy: 5.1150000000000000e+02
      distortion: [ 1.0000000000000000e-02, -2.0000000000000000e-03,
          2.9999999999999997e-04, 0. ]
      fov_deg: 190.
      vehicle_from_camera: !!opencv-matrix
         rows: 4
         cols: 4
         dt: d
         data: [ 0., -9.9999999999999978e-01, 0., 0.,
             -9.9999999999999978e-01, 0., 0., 1.4999999999999999e-01, 0.,
             0., -1., 4.5000000000000000e+00, 0., 0., 0., 1. ]
   -
      name: right
      model: kannala_brandt
      image_size: [ 1024, 1024 ]
      fx: 3.0879409590208576e+02
      fy: 3.0879409590208576e+02
      cx: 5.1150000000000000e+02
      cy: 5.1150000000000000e+02
      distortion: [ 1.0000000000000000e-02, -2.0000000000000000e-03,
          2.9999999999999997e-04, 0. ]
      fov_deg: 190.
      vehicle_from_camera: !!opencv-matrix
         rows: 4
         cols: 4
         dt: d
         data: [ 0., -9.9999999999999978e-01, 0., 0.,
             -9.9999999999999978e-01, 0., 0., -1.4999999999999999e-01,
             0., 0., -1., 4.5000000000000000e+00, 0., 0., 0., 1. ]
ego_body:
   center: [ -4.0000000000000002e-01, 0., 1.1000000000000001e+00 ]
   size: [ 2.3999999999999999e+00, 1.2000000000000000e+00,
       2.2000000000000002e+00 ]
