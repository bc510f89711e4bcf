# A trolley comes head-on through an aisle at 0.25 m/s and turns off at its end.
# Holdout written 2026-12-25 (session 15) after the rules, not tuned on; swept with
# MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-head-on-aisle
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles:
  - {type: polygon, name: shelf north, points: [[-1000, 500], [1000, 500], [1000, 1500], [-1000, 1500]]}
dynamic_obstacles:
  - {type: circle, name: trolley, r: 220, path: [[2300, 0, 1], [-1200, 0, 15], [-1500, -1200, 20]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
