# A box is put down on the path at t = 8 s, about 1 m ahead of the vehicle, and stays:
# the way round it is free.
name: dynamic-box
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: polygon, name: box, points: [[500, -150], [800, -150], [800, 150], [500, 150]], appear: 8}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
