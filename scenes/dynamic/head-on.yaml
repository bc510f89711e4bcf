# An obstacle comes straight at the vehicle along its path at 200 mm/s.
name: dynamic-head-on
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: trolley, r: 200, path: [[2300, 0, 2], [-2300, 0, 25]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
