# Holdout for the obstacle rules, written 2026-12-25 (session 16) after the rules, not tuned on;
# swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-box-diag
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: polygon, name: box, points: [[100, -50], [400, -50], [400, 250], [100, 250]], appear: 6}
start: {x: -2000, y: -1000, phi: 0}
goal: {x: 2000, y: 1000, phi: 0.5}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
