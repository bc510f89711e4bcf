# The vehicle drives diagonally (29 deg, heading 0: its travel points into
# the gap between the front and the left cone) while a person crosses at
# 0.5 m/s, timed to meet it near the middle (written by people, issue 11).
name: dynamic-crossing-diagonal-drive
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[0, -1400, 9.4], [0, 1400, 15.0]]}
start: {x: -2000, y: -1100, phi: 0}
goal: {x: 2000, y: 1100, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
