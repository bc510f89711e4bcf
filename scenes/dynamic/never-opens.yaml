# The only way is a corridor through a wall, and a box stands in it for good: no way exists.
name: dynamic-never-opens
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: polygon, name: wall north, points: [[-300, 450], [300, 450], [300, 1600], [-300, 1600]]}
  - {type: polygon, name: wall south, points: [[-300, -1600], [300, -1600], [300, -450], [-300, -450]]}
dynamic_obstacles:
  - {type: polygon, name: box, points: [[-150, -450], [150, -450], [150, 450], [-150, 450]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
