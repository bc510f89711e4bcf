# Holdout for the obstacle rules, written 2026-12-25 (session 16) after the rules, not tuned on;
# swept with MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-two-boxes
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: polygon, name: box a, points: [[-700, -300], [-400, -300], [-400, 100], [-700, 100]], appear: 4}
  - {type: polygon, name: box b, points: [[600, -100], [900, -100], [900, 300], [600, 300]], appear: 8}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
