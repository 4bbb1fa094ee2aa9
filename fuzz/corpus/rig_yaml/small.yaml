%YAML:1.0
---
format_version: 1
cameras:
   - { name: left, model: kannala_brandt, image_size: [ 32, 32 ], fx: 9.6, fy: 9.6, cx: 15.5,
       cy: 15.5, distortion: [ 0., 0., 0., 0. ], fov_deg: 190.,
       vehicle_from_camera: !!opencv-matrix { rows: 4, cols: 4, dt: d,
          data: [ 0., -1., 0., 0., -1., 0., 0., 0.15, 0., 0., -1., 4.5, 0., 0., 0., 1. ] } }
   - { name: right, model: kannala_brandt, image_size: [ 32, 32 ], fx: 9.6, fy: 9.6, cx: 15.5,
       cy: 15.5, distortion: [ 0.01, 0., 0., 0. ], fov_deg: 190.,
       vehicle_from_camera: !!opencv-matrix { rows: 4, cols: 4, dt: d,
          data: [ 0., -1., 0., 0., -1., 0., 0., -0.15, 0., 0., -1., 4.5, 0., 0., 0., 1. ] } }
ego_body: { center: [ -0.4, 0., 1.1 ], size: [ 2.4, 1.2, 2.2 ] }
