# warehouse-basic: the ego forklift stands in the main aisle of a small warehouse; a few people
# walk or stand around it, a few pallets and small obstacles lie about.
name: warehouse-basic
description: Ego standing in an aisle, a few pedestrians and obstacles
seed: 11
frame_rate_hz: 10
duration_s: 10
floor:
  size: [40, 30]
  brightness: 0.5
  lanes:
    - {from: [-19, -1.9], to: [19, -1.9], width: 0.12, color: yellow}
    - {from: [-19, 1.9], to: [19, 1.9], width: 0.12, color: yellow}
    - {from: [-19, -6], to: [19, -6], width: 0.1, color: white, dashed: true}
racks:
  - {start: [-18, 3.2], length: 16.2, depth: 1.1, height: 4.2, levels: 4}
  - {start: [1.8, 3.2], length: 16.2, depth: 1.1, height: 4.2, levels: 4}
  - {start: [-18, 7.8], length: 16.2, depth: 1.1, height: 4.2, levels: 4}
  - {start: [-18, 8.9], length: 16.2, depth: 1.1, height: 4.2, levels: 4}
  - {start: [1.8, 7.8], length: 16.2, depth: 1.1, height: 4.2, levels: 4}
  - {start: [1.8, 8.9], length: 16.2, depth: 1.1, height: 4.2, levels: 4}
  - {start: [-18, -10.2], length: 16.2, depth: 1.1, height: 3.4, levels: 3}
  - {start: [1.8, -10.2], length: 16.2, depth: 1.1, height: 3.4, levels: 3}
pillars:
  - {at: [-10, -14.5]}
  - {at: [0, -14.5]}
  - {at: [10, -14.5]}
  - {at: [-10, 14.5]}
  - {at: [0, 14.5]}
  - {at: [10, 14.5]}
obstacles:
  - {type: loaded_pallet, at: [4.5, -3.5], yaw_deg: 10}
  - {type: pallet, at: [-3.5, -4.2], stack: 3}
  - {type: boxes, at: [6.5, 0.9], stack: 2, yaw_deg: 25}
  - {type: box, at: [-2.5, 1.2], yaw_deg: 40}
  - {type: barrel, at: [-6, -3.8]}
  - {type: cone, at: [2.6, -1.2]}
  - {type: cone, at: [3.3, -1.4]}
  - {type: crate, at: [-5.2, 0.8], stack: 2}
  - {type: bin, at: [9, -4.5]}
pedestrians:
  - {waypoints: [[-8, -0.8], [8, -0.8]], speed: 1.3, clothing: vest, helmet: yes}
  - {waypoints: [[3, 2.4], [3, -5]], speed: 1.0, start_s: 1.0}
  - {waypoints: [[-2.5, -2.6]], yaw_deg: 60, clothing: dark}
  - {waypoints: [[6, -6.5], [-6, -6.5]], speed: 1.5, carry: box}
  - {waypoints: [[-1.5, 5.8], [-9, 5.8]], speed: 0.9, clothing: patterned}
agvs:
  - {type: pallet_agv, waypoints: [[-16, -7.8], [16, -7.8]], speed: 1.2}
ego:
  waypoints: [[0, 0]]
  speed: 0
  yaw_deg: 0
