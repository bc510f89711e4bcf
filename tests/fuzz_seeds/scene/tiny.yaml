name: tiny
workspace: {xmin: 0, xmax: 1000, ymin: 0, ymax: 800}
vehicle_radius: 100
obstacles:
  - {type: polygon, points: [[100, 100], [300, 100], [200, 300]]}
  - {type: circle, x: 600, y: 400, r: 50}
start: {x: 150, y: 600}
goal: {x: 850, y: 150, phi: 1.57}
limits: {v: 300, a: 500}
