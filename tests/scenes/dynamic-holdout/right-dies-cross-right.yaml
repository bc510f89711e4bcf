# Holdout for the obstacle rules, written 2026-12-25 (session 16) after the rules, not tuned on;
# swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-right-dies-cross-right
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[300, -1400, 9], [300, 1400, 16]]}
sonars:
  - {address: 0x11, x: 0, y: -180, phi: -1.5708, fail_at: 4}
  - {address: 0x12, x: 200, y: 0, phi: 0}
  - {address: 0x13, x: 0, y: 180, phi: 1.5708}
  - {address: 0x14, x: -200, y: 0, phi: 3.14159}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
