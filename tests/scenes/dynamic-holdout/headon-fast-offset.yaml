# Holdout for the obstacle rules, written 2026-12-25 (session 16) after the rules, not tuned on;
# swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-headon-fast-offset
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: trolley, r: 250, path: [[2300, -150, 3], [-2300, -150, 16]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
