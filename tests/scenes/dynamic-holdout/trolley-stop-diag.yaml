# Holdout for the obstacle rules (docs/safety.md "A person who stops on the way"), written
# 2026-12-25 after the rules, not tuned on; swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-trolley-stop-diag
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles: []
dynamic_obstacles:
  - {type: circle, name: trolley, r: 220, path: [[1300, 1300, 3], [-200, 110, 9], [-200, 110, 14], [-1500, -1300, 22]]}
start: {x: -2000, y: 1100, phi: 0}
goal: {x: 2000, y: -1100, phi: 0}
