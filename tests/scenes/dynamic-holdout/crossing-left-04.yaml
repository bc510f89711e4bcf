# Holdout for the obstacle rules (docs/safety.md "A person who stops on the way"), written
# 2026-12-25 after the rules, not tuned on; swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-crossing-left-04
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[300, 1400, 6], [300, -1400, 13]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
