# A box put down 650 mm ahead of the driving vehicle, a corner towards it, beside a
# pillar. The vehicle stops, turns and sidesteps; meanwhile the corner it first saw
# lies between the front and the right cone, and its points age out unseen. The plan
# that turns back towards the goal must still know the corner
# (tests/test_engine_safety.cpp, AnObstacleOutOfEveryConeIsStillPlannedAround).
name: box-corner-in-a-blind-sector
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: circle, name: pillar, x: -200, y: 900, r: 250}
dynamic_obstacles:
  - {type: polygon, name: box, points: [[-300, -100], [0, -300], [200, 0], [-100, 200]], appear: 6.5}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 200, phi: 1.0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
