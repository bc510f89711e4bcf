# The only aisle is blocked for good: stop, exit blocked.
# Holdout written 2026-12-25 (session 15) after the rules, not tuned on; swept with
# MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-never-opens-aisle
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles:
  - {type: polygon, name: wall north, points: [[-200, 420], [200, 420], [200, 1600], [-200, 1600]]}
  - {type: polygon, name: wall south, points: [[-200, -1600], [200, -1600], [200, -420], [-200, -420]]}
dynamic_obstacles:
  - {type: polygon, name: crate, points: [[-150, -420], [150, -420], [150, 420], [-150, 420]], appear: 4}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
