# Holdout for the obstacle rules (docs/safety.md "A person who stops on the way"), written
# 2026-12-25 after the rules, not tuned on; swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-never-opens-gap
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles:
  - {type: polygon, name: wall north, points: [[-500, 350], [-200, 350], [-200, 1600], [-500, 1600]]}
  - {type: polygon, name: wall south, points: [[-500, -1600], [-200, -1600], [-200, -350], [-500, -350]]}
dynamic_obstacles:
  - {type: polygon, name: crate, points: [[-480, -350], [-220, -350], [-220, 350], [-480, 350]], appear: 4}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
