# Holdout for the obstacle rules, written 2026-12-25 (session 16) after the rules, not tuned on;
# swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-corridor-west
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: polygon, name: wall north, points: [[-400, 480], [400, 480], [400, 1600], [-400, 1600]]}
  - {type: polygon, name: wall south, points: [[-400, -1600], [400, -1600], [400, -480], [-400, -480]]}
dynamic_obstacles:
  - {type: polygon, name: pallet, points: [[-200, -480], [200, -480], [200, 480], [-200, 480]], vanish: 18}
start: {x: 2200, y: 0, phi: 3.14159}
goal: {x: -2200, y: 0, phi: 3.14159}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
