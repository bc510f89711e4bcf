# A diagonal mission; a trolley comes in from the side at 0.25 m/s across the
# diagonal leg and stops for a while where the leg passes, then goes on
# (written by hostobs2: an approach from the side on a diagonal leg).
name: dynamic-side-diagonal
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: trolley, r: 220, path: [[1400, -1300, 3], [200, -300, 9.2], [200, -300, 14], [-1300, 1100, 22]]}
start: {x: -2000, y: -1100, phi: 0}
goal: {x: 2000, y: 1100, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
