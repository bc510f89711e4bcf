# A box is put down about 1.2 m ahead of the driving vehicle at t = 7 s, beside a pillar; the goal
# heading turns the vehicle on the way (the box passes cones and blind sectors). The way round it
# is free. Issue 11: plans from rest beside the box that the protective field stopped at once
# (a livelock "blocked for 60 s"), false "new obstacle" stops for a box forgotten in a blind sector.
name: dynamic-box-late
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: circle, name: pillar, x: 100, y: -1000, r: 200}
dynamic_obstacles:
  - {type: polygon, name: box, points: [[100, -100], [350, -100], [350, 200], [100, 200]], appear: 7}
start: {x: -2000, y: 0, phi: 0}
goal: {x: 2000, y: 0, phi: -1.5708}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
