# The front sensor dies at 5 s (the heading turns: the rear one looks ahead); a
# trolley comes head-on at 200 mm/s, 100 mm off the centre line. Last seen by a cone's
# edge, it passes beside the waiting vehicle in a blind sector
# (tests/test_engine_safety.cpp, AMoverOutOfViewHoldsTheVehicleUntilASlowerBodyHasPassed).
name: trolley-head-on-front-sensor-dead
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: circle, name: trolley, r: 200, path: [[2300, 100, 10], [-2300, 100, 33]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
sonars:
  - {address: 0x11, x: 0, y: -180, phi: -1.5708}
  - {address: 0x12, x: 200, y: 0, phi: 0, fail_at: 5}
  - {address: 0x13, x: 0, y: 180, phi: 1.5708}
  - {address: 0x14, x: -200, y: 0, phi: 3.14159}
