# The rear sonar dies at 4 s; a person crossing ahead at 10-13 s makes the
# vehicle stop and look for a way round. A detour that backs away would need
# the dead sensor (fail safe: not taken); the way forward, once the person has
# passed, needs only live ones: the goal is reached.
name: dynamic-sonar-dies-rear
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: circle, name: pillar, x: 0, y: -200, r: 250}
sonars:
  - {address: 0x11, x: 0, y: -180, phi: -1.5708}
  - {address: 0x12, x: 200, y: 0, phi: 0}
  - {address: 0x13, x: 0, y: 180, phi: 1.5708}
  - {address: 0x14, x: -200, y: 0, phi: 3.14159, fail_at: 4}
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[1200, -1400, 10], [1200, 1400, 13]]}
start: {x: -2000, y: -600, phi: 0}
goal: {x: 2000, y: 300, phi: 0}
