cam0:
  camera_model: pinhole
  intrinsics: [300.0, 301.0, 512.0, 510.0]
  distortion_model: equidistant
  distortion_coeffs: [0.01, -0.002, 0.0003, 0.0]
  resolution: [1024, 1024]
cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.30]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  intrinsics: [299.0, 300.0, 511.0, 512.0]
  distortion_model: equidistant
  distortion_coeffs: [0.01, -0.002, 0.0003, 0.0]
  resolution: [1024, 1024]
