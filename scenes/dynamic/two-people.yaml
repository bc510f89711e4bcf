# Two people cross the straight path at different angles and speeds (written
# by hostobs2 to check the sweep on something the safety layer was not tuned
# to): one walks across from the left at 0.4 m/s, the other diagonally from
# behind-right to front-left at 0.3 m/s, both where the vehicle would be.
name: dynamic-two-people
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person left, r: 200, path: [[-600, 1400, 4], [-600, -1400, 11]]}
  - {type: circle, name: person diagonal, r: 180, path: [[200, -1400, 6], [1400, 1400, 16]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
