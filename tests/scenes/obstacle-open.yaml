# An open hall for the obstacle tests: a straight mission along x, no static
# obstacle on it; the tests add dynamic obstacles (docs/scene-format.md).
name: obstacle-open
workspace: {xmin: -3000, xmax: 3000, ymin: -1500, ymax: 1500}
vehicle_radius: 275
safety_margin: 40
obstacles:
  - {type: polygon, name: shelf, points: [[-500, 1200], [500, 1200], [500, 1500], [-500, 1500]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
