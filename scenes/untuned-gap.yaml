# Written without tuning: no safety_margin, so the default (60 mm) applies.
# A wall across the hall leaves one gap 660 mm wide, 110 mm more than the
# vehicle's 550 mm: narrower than the vehicle plus twice the margin. The path
# is planned with the margin reduced to what fits (55 mm) and runs through the
# middle of the gap instead of grazing its lower edge.
name: untuned-gap
workspace: {xmin: -2000, xmax: 2000, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles:
  - {type: polygon, name: wall below the gap, points: [[-100, -1500], [100, -1500], [100, -30], [-100, -30]]}
  - {type: polygon, name: wall above the gap, points: [[-100, 630], [100, 630], [100, 1500], [-100, 1500]]}
start: {x: -1500, y: -900, phi: 0}
goal: {x: 1500, y: -600, phi: 1.5708}
