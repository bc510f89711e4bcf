# A person crosses the straight path from right to left while the vehicle drives by:
# without sonars they meet near x = 0 at about t = 11 s.
name: dynamic-crossing
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[0, -1400, 8], [0, 1400, 14]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
