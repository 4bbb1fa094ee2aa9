# calibration-board: a 9x6 (inner corners) chessboard with 0.12 m squares held in front of the
# standing rig at 24 poses, one a frame; for `omnistereo calibrate --board 9x6 --square 0.12`.
name: calibration-board
description: A chessboard moved in front of the rig at 24 poses, for calibrate
seed: 5
frame_rate_hz: 2
duration_s: 12
floor:
  size: [20, 20]
  brightness: 0.4
structure: {walls: true, wall_height: 6, ceiling_height: 7}
lighting: {height: 6.5, spacing: [5, 5], offset: [2.5, 2.5], ambient: 0.5}
sensor: {noise_sigma: 1.0, exposure_variation: 0.0, right_gain: 1.0}
board:
  enabled: true
  cols: 9
  rows: 6
  square_m: 0.12
  poses: 24
  max_angle_deg: 65
ego:
  waypoints: [[0, 0]]
