# An L-shaped corridor made of one non-convex polygon wall: tests polygon
# inflation at concave corners and a long, narrow route.
name: corridor
workspace: {xmin: -1500, xmax: 1500, ymin: -1500, ymax: 1500}
vehicle_radius: 250
safety_margin: 20
blend_radius: 1000
obstacles:
  - {type: polygon, name: L wall, points: [[-700, -1500], [-700, 700], [1500, 700], [1500, 1500], [-1500, 1500], [-1500, -1500]]}
  - {type: polygon, name: inner block, points: [[-100, -1500], [1500, -1500], [1500, 100], [-100, 100]]}
start: {x: -400, y: -1200, phi: 0}
goal: {x: 1200, y: 400, phi: 0}
