# An 8 x 6 m warehouse: three racks as rectangles, a charging station and a
# column; the vehicle crosses from the loading bay to the far aisle.
name: warehouse
workspace: {xmin: -4000, xmax: 4000, ymin: -3000, ymax: 3000}
vehicle_radius: 275
safety_margin: 50
blend_radius: 1500
obstacles:
  - {type: polygon, name: rack A, points: [[-2500, -2000], [-2000, -2000], [-2000, 1500], [-2500, 1500]]}
  - {type: polygon, name: rack B, points: [[-800, -1500], [-300, -1500], [-300, 3000], [-800, 3000]]}
  - {type: polygon, name: rack C, points: [[1000, -3000], [1500, -3000], [1500, 1000], [1000, 1000]]}
  - {type: polygon, name: charger, points: [[2500, 2000], [3200, 2000], [3200, 2600], [2500, 2600]]}
  - {type: circle, name: column, x: 2500, y: -500, r: 250}
start: {x: -3500, y: -2500, phi: 0}
goal: {x: 3500, y: -2000, phi: 3.1416}
