# A person hurries across the straight path from left to right at 0.8 m/s,
# timed to meet the vehicle near x = 300 (written by people, issue 11: a
# faster walker from the other side than crossing.yaml's).
name: dynamic-crossing-left-fast
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[300, 1400, 10.8], [300, -1400, 14.3]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
