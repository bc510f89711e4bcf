# A smaller vehicle driving diagonally; a box is put down on its way at 6 s.
# Holdout written 2026-12-25 (session 15) after the rules, not tuned on; swept with
# MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-small-box-diag
workspace: {xmin: -2500, xmax: 2500, ymin: -1800, ymax: 1800}
vehicle_radius: 220
limits: {v: 250, a: 180, omega: 3.0, alpha: 2.5}
obstacles:
  - {type: circle, name: pillar, x: -1200, y: 900, r: 200}
dynamic_obstacles:
  - {type: polygon, name: box, points: [[300, 0], [700, 0], [700, 350], [300, 350]], appear: 6}
start: {x: -2000, y: -1300, phi: 0}
goal: {x: 2000, y: 1300, phi: 0}
