# warehouse-busy: the ego forklift drives down the main aisle of a large warehouse at 1.5 m/s past
# racks, clutter, AGVs and many people, some walking in groups, some carrying boxes, some standing.
name: warehouse-busy
description: Ego moving, many pedestrians including groups, AGVs and clutter
seed: 23
frame_rate_hz: 10
duration_s: 20
floor:
  size: [50, 36]
  brightness: 0.48
  texture: 1.2
  lanes:
    - {from: [-24, -2.2], to: [24, -2.2], width: 0.12, color: yellow}
    - {from: [-24, 2.2], to: [24, 2.2], width: 0.12, color: yellow}
    - {from: [-1.2, -17], to: [-1.2, 17], width: 0.1, color: yellow}
    - {from: [1.2, -17], to: [1.2, 17], width: 0.1, color: yellow}
    - {from: [-24, 0], to: [24, 0], width: 0.1, color: white, dashed: true}
    - {from: [6, -3.5], to: [6, -2.4], width: 0.5, color: white}
    - {from: [7, -3.5], to: [7, -2.4], width: 0.5, color: white}
    - {from: [8, -3.5], to: [8, -2.4], width: 0.5, color: white}
structure: {wall_height: 9, ceiling_height: 10}
lighting: {height: 9, spacing: [6, 5], offset: [3, 2.5], ambient: 0.3}
pillars:
  - {at: [-12, -17.5], size: 0.5}
  - {at: [12, 17.5], size: 0.5}
  - {at: [-24.5, -17.5]}
  - {at: [24.5, 17.5]}
racks:
  - {start: [-23, 3.4], length: 21.6, height: 4.0, levels: 4, fill: 0.8}
  - {start: [2, 3.4], length: 21.6, height: 4.0, levels: 4, fill: 0.7}
  - {start: [-23, 8.0], length: 21.6, height: 5.0, levels: 5, fill: 0.85}
  - {start: [-23, 9.1], length: 21.6, height: 5.0, levels: 5, fill: 0.6}
  - {start: [2, 8.0], length: 21.6, height: 5.0, levels: 5, fill: 0.9}
  - {start: [2, 9.1], length: 21.6, height: 5.0, levels: 5, fill: 0.75}
  - {start: [-23, 13.6], length: 21.6, height: 5.0, levels: 5}
  - {start: [2, 13.6], length: 21.6, height: 5.0, levels: 5}
  - {start: [-23, -4.5], length: 21.6, height: 4.0, levels: 4, fill: 0.8}
  - {start: [2, -4.5], length: 21.6, height: 4.0, levels: 4, fill: 0.65}
  - {start: [-23, -10.2], length: 21.6, height: 5.0, levels: 5}
  - {start: [-23, -9.1], length: 21.6, height: 5.0, levels: 5, fill: 0.7}
  - {start: [2, -10.2], length: 21.6, height: 5.0, levels: 5, fill: 0.6}
  - {start: [2, -9.1], length: 21.6, height: 5.0, levels: 5}
  - {start: [-23, -15.0], length: 21.6, height: 4.5, levels: 4}
  - {start: [2, -15.0], length: 21.6, height: 4.5, levels: 4}
obstacles:
  - {type: loaded_pallet, at: [-10, 2.9], yaw_deg: 90}
  - {type: loaded_pallet, at: [-8.7, 2.9], yaw_deg: 90}
  - {type: pallet, at: [-6, -3.0], stack: 4}
  - {type: pallet, at: [-4.5, -3.0], stack: 2, yaw_deg: 4}
  - {type: boxes, at: [4, 2.8], stack: 3}
  - {type: boxes, at: [5.2, 2.8], stack: 1, yaw_deg: 12}
  - {type: box, at: [9, 2.9], yaw_deg: 30}
  - {type: box, at: [-15, -3.0], yaw_deg: 70}
  - {type: barrel, at: [14, 2.8]}
  - {type: barrel, at: [14.7, 2.9]}
  - {type: barrel, at: [14.3, -3.05]}
  - {type: cone, at: [-1.5, 3.0]}
  - {type: cone, at: [-1.5, -3.0]}
  - {type: cone, at: [18, 2.9]}
  - {type: bin, at: [0.2, 4.9]}
  - {type: crate, at: [-19, 2.8], stack: 3}
  - {type: crate, at: [-18.2, 2.8], stack: 1}
  - {type: bag, at: [7, 2.9], yaw_deg: 20}
  - {type: boxes, at: [0.3, -6.8], stack: 2}
  - {type: loaded_pallet, at: [-21, 11.6], yaw_deg: 3}
  - {type: pallet, at: [20, -12.5], stack: 3}
  - {type: cone, at: [0.5, -14.5]}
  - {type: box, at: [-0.3, 11.5], yaw_deg: 15}
pedestrians:
  - {waypoints: [[-20, 1.4], [20, 1.4]], speed: 1.2, clothing: vest, helmet: yes}
  - {waypoints: [[16, -2.1], [-16, -2.1]], speed: 1.4, group: 2}
  - {waypoints: [[8, -2.6], [8, 2.6]], speed: 1.3, start_s: 0.5, loop: false}
  - {waypoints: [[0.9, -14], [0.9, 14]], speed: 1.1, group: 3, start_s: 1}
  - {waypoints: [[-10, 6.2], [10, 6.2]], speed: 1.0, carry: box}
  - {waypoints: [[12, 7.3], [-6, 7.3]], speed: 1.5}
  - {waypoints: [[-14, -6.8], [-2, -6.8]], speed: 0.8, clothing: vest}
  - {waypoints: [[-4, -7.0]], yaw_deg: 90, clothing: vest, helmet: yes}
  - {waypoints: [[-3.3, -6.6]], yaw_deg: -90, clothing: dark}
  - {waypoints: [[5, 11.0], [20, 11.0]], speed: 1.2, carry: box}
  - {waypoints: [[-19, 11.0], [-4, 11.0]], speed: 1.6}
  - {waypoints: [[10, -12.8], [-10, -12.8]], speed: 1.0, group: 2}
  - {waypoints: [[-11, 2.8]], yaw_deg: 180, clothing: vest}
  - {waypoints: [[11, -3.15]], yaw_deg: 90, clothing: patterned}
  - {waypoints: [[-20, -16.5], [20, -16.5]], speed: 1.3, clothing: light}
  - {waypoints: [[3, 16.5], [-20, 16.5]], speed: 1.4}
  # Near the ego early on: a pair walking along with it, one crossing just ahead, one waiting.
  - {waypoints: [[-17, -2.05], [16, -2.05]], speed: 1.4, group: 2, clothing: vest}
  - {waypoints: [[-12.5, -2.6], [-12.5, 2.6]], speed: 1.3, loop: false}
  - {waypoints: [[-6, 2.3]], yaw_deg: -90, clothing: dark, helmet: yes}
agvs:
  - {type: forklift, waypoints: [[20, -0.9], [-20, -0.9]], speed: 1.6, start_s: 2}
  - {type: pallet_agv, waypoints: [[-0.9, -16], [-0.9, 16]], speed: 1.0}
  - {type: tugger, waypoints: [[-22, 12.6], [22, 12.6]], speed: 1.8}
  - {type: forklift, waypoints: [[16, 6.0]], yaw_deg: 180, load: false}
  - {type: pallet_agv, waypoints: [[-20, -11.3], [20, -11.3]], speed: 1.4, start_s: 3}
ego:
  waypoints: [[-18, 0.3], [18, 0.3]]
  speed: 1.5
