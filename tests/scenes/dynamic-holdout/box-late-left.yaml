# Holdout for the obstacle rules (docs/safety.md "A person who stops on the way"), written
# 2026-12-25 after the rules, not tuned on; swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-box-late-left
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles:
  - {type: circle, name: pillar, x: 300, y: 900, r: 250}
dynamic_obstacles:
  - {type: polygon, name: box, points: [[200, -150], [450, -150], [450, 120], [200, 120]], appear: 9}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 1.5708}
