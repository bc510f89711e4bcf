# Faster limits than the shipped scenes (0.3 m/s): a person crosses at 0.5 m/s.
# Holdout written 2026-12-25 (session 15) after the rules, not tuned on; swept with
# MECANUM_DYNAMIC_DIR=tests/scenes/dynamic-holdout.
name: holdout-fast-crossing
workspace: {xmin: -3000, xmax: 3000, ymin: -2000, ymax: 2000}
vehicle_radius: 275
limits: {v: 300, a: 200, omega: 3.0, alpha: 2.5}
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[300, -1900, 6], [300, 1900, 13.6]]}
start: {x: -2600, y: 300, phi: 0}
goal: {x: 2600, y: -300, phi: 0.5}
