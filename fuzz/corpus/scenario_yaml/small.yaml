name: small
seed: 3
frame_rate_hz: 10
duration_s: 1
floor: {size: [20, 20]}
pillars:
  - {at: [4, 4]}
racks:
  - {start: [-5, 5], length: 6, yaw_deg: 0, levels: 3}
obstacles:
  - {type: boxes, at: [2, -2], stack: 2}
  - {type: cone, at: [-2, -2]}
pedestrians:
  - {waypoints: [[-3, 0], [3, 0]], speed: 1.2, group: 2, clothing: vest}
  - {waypoints: [[1, 1]], yaw_deg: 30}
agvs:
  - {type: forklift, waypoints: [[-4, -4], [4, -4]], speed: 1.0}
