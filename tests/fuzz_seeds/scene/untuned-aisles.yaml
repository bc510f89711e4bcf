# Written without tuning: no safety_margin, so the default (60 mm) applies.
# A 6 x 4 m store room: three shelves leave aisles of 1000 mm at their ends
# and a column stands beyond the third; every passage is wide
# enough for the full margin, so nothing is reduced.
name: untuned-aisles
workspace: {xmin: -3000, xmax: 3000, ymin: -2000, ymax: 2000}
vehicle_radius: 275
obstacles:
  - {type: polygon, name: shelf A, points: [[-1800, -2000], [-1300, -2000], [-1300, 1000], [-1800, 1000]]}
  - {type: polygon, name: shelf B, points: [[-400, -1000], [100, -1000], [100, 2000], [-400, 2000]]}
  - {type: polygon, name: shelf C, points: [[1000, -2000], [1500, -2000], [1500, 1000], [1000, 1000]]}
  - {type: circle, name: column, x: 2300, y: 500, r: 150}
start: {x: -2500, y: -1500, phi: 0}
goal: {x: 2500, y: -1500, phi: 3.1416}
