# A round trip (the goal beside the start, a via point at the far end) with a person crossing
# on the way out and another on the way back, more than the blocked timeout later: the second
# stop is no nearer the goal than the first, but the via point passed between them is progress
# (EngineSafety.ARoundTripStoppedOnTheWayOutAndBackIsNotBlocked).
name: round-trip-two-crossings
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: out, r: 200, path: [[-800, -1400, 4], [-800, 1400, 10]]}
  - {type: circle, name: back, r: 200, path: [[-1000, -1400, 38], [-1000, 1400, 44]]}
start: {x: -2000, y: 0, phi: 0}
goal: {x: -1900, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
