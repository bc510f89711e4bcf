# A person strolls across the straight path from right to left at 0.3 m/s,
# timed to meet the vehicle near x = -300: on a collision course they stay
# 56 deg off the direction of travel, deep in the gap between the front and
# the right cone (written by people, issue 11).
name: dynamic-crossing-slow
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[-300, -1400, 5.6], [-300, 1400, 14.9]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
