# An 18 x 12 m hall for 50 vehicles (mecanum fleet-sim --vehicles 50, its benchmark):
# fleet-sim spreads the vehicles as far apart as the hall allows, here on a 2 m grid
# (x = -8 .. 8 m, y = -5 .. 5 m), so every vehicle has a lane of its own along x
# between two racks, and its sonars do not take its neighbours for obstacles in its
# way. Three rows of racks (with a cross aisle at x = 0) lie between the vehicle rows,
# four columns between the racks.
name: fleet-hall
workspace: {xmin: -9000, xmax: 9000, ymin: -6000, ymax: 6000}
vehicle_radius: 275
safety_margin: 50
obstacles:
  - {type: polygon, name: rack 1 west, points: [[-7000, -4250], [-1000, -4250], [-1000, -3750], [-7000, -3750]]}
  - {type: polygon, name: rack 1 east, points: [[1000, -4250], [7000, -4250], [7000, -3750], [1000, -3750]]}
  - {type: polygon, name: rack 2 west, points: [[-7000, -250], [-1000, -250], [-1000, 250], [-7000, 250]]}
  - {type: polygon, name: rack 2 east, points: [[1000, -250], [7000, -250], [7000, 250], [1000, 250]]}
  - {type: polygon, name: rack 3 west, points: [[-7000, 3750], [-1000, 3750], [-1000, 4250], [-7000, 4250]]}
  - {type: polygon, name: rack 3 east, points: [[1000, 3750], [7000, 3750], [7000, 4250], [1000, 4250]]}
  - {type: circle, name: column SW, x: -3000, y: -2000, r: 200}
  - {type: circle, name: column SE, x: 3000, y: -2000, r: 200}
  - {type: circle, name: column NW, x: -3000, y: 2000, r: 200}
  - {type: circle, name: column NE, x: 3000, y: 2000, r: 200}
start: {x: -8000, y: -5000, phi: 0}
goal: {x: 8000, y: 5000, phi: 0}
