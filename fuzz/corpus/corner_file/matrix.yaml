%YAML:1.0
---
image_0: !!opencv-matrix
   rows: 2
   cols: 1
   dt: "3d"
   data: [ 0., 0., 0., 1., 0., 0. ]
