# Holdout for the obstacle rules, written 2026-12-25 (session 16) after the rules, not tuned on;
# swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-cross-vertical
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[-1800, 100, 4], [1800, 100, 11]]}
start: {x: 0, y: -1250, phi: 1.5708}
goal: {x: 0, y: 1250, phi: 1.5708}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
