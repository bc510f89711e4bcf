# Holdout for the obstacle rules (docs/safety.md "A person who stops on the way"), written
# 2026-12-25 after the rules, not tuned on; swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-door-opens
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles:
  - {type: polygon, name: wall north, points: [[200, 400], [500, 400], [500, 1600], [200, 1600]]}
  - {type: polygon, name: wall south, points: [[200, -1600], [500, -1600], [500, -400], [200, -400]]}
dynamic_obstacles:
  - {type: polygon, name: cart, points: [[250, -400], [450, -400], [450, 400], [250, 400]], appear: 3, vanish: 20}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
