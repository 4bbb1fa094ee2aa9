cam0: &c
  camera_model: pinhole
  intrinsics: [30, 30, 32, 24]
  distortion_model: equidistant
  distortion_coeffs: [0, 0, 0, 0]
  resolution: [64, 48]
cam1: {camera_model: pinhole, intrinsics: [30, 30, 32, 24], distortion_model: equidistant, distortion_coeffs: [0, 0, 0, 0], resolution: [64, 48], T_cn_cnm1: [[1, 0, 0, -0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}
