# occlusion: the ego stands between two rack rows; people walk in the next aisles where the racks
# hide them partly, stand behind tall loaded pallets, and walk in tight groups that hide each other.
name: occlusion
description: People partly hidden by racks, pallets and each other
seed: 37
frame_rate_hz: 10
duration_s: 10
floor:
  size: [36, 30]
  lanes:
    - {from: [-17, -1.6], to: [17, -1.6], width: 0.1, color: yellow}
    - {from: [-17, 1.6], to: [17, 1.6], width: 0.1, color: yellow}
lighting: {spacing: [6, 6], offset: [3, 3]}
racks:
  - {start: [-16, 2.4], length: 13.5, height: 3.0, levels: 3, fill: 0.55}
  - {start: [1.5, 2.4], length: 13.5, height: 3.0, levels: 3, fill: 0.55}
  - {start: [-16, 7.0], length: 13.5, height: 4.0, levels: 4}
  - {start: [1.5, 7.0], length: 13.5, height: 4.0, levels: 4}
  - {start: [-16, -3.5], length: 13.5, height: 3.0, levels: 3, fill: 0.55}
  - {start: [1.5, -3.5], length: 13.5, height: 3.0, levels: 3, fill: 0.55}
  - {start: [-16, -8.1], length: 13.5, height: 4.0, levels: 4}
  - {start: [1.5, -8.1], length: 13.5, height: 4.0, levels: 4}
obstacles:
  - {type: loaded_pallet, at: [3.2, 1.6], yaw_deg: 0}
  - {type: loaded_pallet, at: [-3.6, 1.5], yaw_deg: 90}
  - {type: boxes, at: [-6.5, 1.6], stack: 4}
  - {type: loaded_pallet, at: [7.5, 1.5], yaw_deg: 5}
  - {type: bin, at: [-1.5, -5.0]}
pedestrians:
  # In the next aisles, behind the racks as the cameras see them.
  - {waypoints: [[-12, 5.2], [12, 5.2]], speed: 1.2}
  - {waypoints: [[10, 4.6], [-10, 4.6]], speed: 1.0, clothing: vest}
  - {waypoints: [[-11, -5.4], [11, -5.4]], speed: 1.4, group: 2}
  # Behind the tall loads in the ego's aisle.
  - {waypoints: [[4.3, 1.9]], yaw_deg: 90, clothing: dark}
  - {waypoints: [[-4.7, 1.8]], yaw_deg: 0}
  - {waypoints: [[-7.4, 1.8]], yaw_deg: -30, clothing: vest, helmet: yes}
  - {waypoints: [[8.6, 1.7]], yaw_deg: 180, carry: box}
  # Groups hiding each other.
  - {waypoints: [[-5, -1.6], [12, -1.6]], speed: 1.1, group: 2, start_s: 0.5}
  - {waypoints: [[-9, -1.6]], yaw_deg: 45, group: 3}
  - {waypoints: [[1.2, 5.8], [1.2, -5.8]], speed: 1.3}
agvs:
  - {type: forklift, waypoints: [[-14, 9.6], [14, 9.6]], speed: 1.4}
ego:
  waypoints: [[0, 0]]
  yaw_deg: 0
