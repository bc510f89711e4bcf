# The front sonar dies at t = 5 s; at t = 9 s a box is put down on the path ahead.
name: dynamic-sonar-dies
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: polygon, name: box, points: [[500, -150], [800, -150], [800, 150], [500, 150]], appear: 9}
sonars:
  - {address: 0x11, x: 0, y: -180, phi: -1.5708}
  - {address: 0x12, x: 200, y: 0, phi: 0, fail_at: 5}
  - {address: 0x13, x: 0, y: 180, phi: 1.5708}
  - {address: 0x14, x: -200, y: 0, phi: 3.14159}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
