# A person steps onto the way from the left and crosses it at 0.4 m/s while the vehicle
# comes: a protective stop for the new object, then the person walks on across.
# EngineSafety.APersonCrossingAfterANewObjectStopIsWaitedFor (docs/safety.md).
name: person-crossing-after-a-new-object-stop
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
obstacles: []
dynamic_obstacles:
  - {type: circle, name: person, r: 200, path: [[350, 1400, 6.5], [350, -1400, 13.5]]}
start: {x: -2200, y: 0, phi: 0}
goal: {x: 2200, y: 0, phi: 0}
