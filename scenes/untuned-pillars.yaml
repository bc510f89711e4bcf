# Written without tuning: no safety_margin, so the default (60 mm) applies.
# A row of pillars across the hall; the only way through is between the two
# middle pillars, 630 mm apart (80 mm more than the vehicle): the margin is
# reduced to 40 mm there and the path is centred between them. A crate near
# the start and one near the goal leave room for the full margin.
name: untuned-pillars
workspace: {xmin: -2000, xmax: 2000, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: circle, name: pillar 1, x: 0, y: -1300, r: 200}
  - {type: circle, name: pillar 2, x: 0, y: -515, r: 200}
  - {type: circle, name: pillar 3, x: 0, y: 515, r: 200}
  - {type: circle, name: pillar 4, x: 0, y: 1300, r: 200}
  - {type: polygon, name: crate 1, points: [[-1300, -200], [-900, -200], [-900, 200], [-1300, 200]]}
  - {type: polygon, name: crate 2, points: [[800, 300], [1200, 300], [1200, 700], [800, 700]]}
start: {x: -1600, y: 900, phi: 0}
goal: {x: 1500, y: -1000, phi: -1.5708}
