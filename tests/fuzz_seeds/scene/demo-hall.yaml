# The demo scene (make demo): a 4 x 3 m hall. A wall with a gap at its top end
# and two pillars force a detour; the goal heading asks for a quarter turn.
name: demo-hall
workspace: {xmin: -2000, xmax: 2000, ymin: -1500, ymax: 1500}
vehicle_radius: 275
safety_margin: 40
obstacles:
  - {type: polygon, name: wall, points: [[-200, -1800], [0, -1800], [0, 600], [-200, 600]]}
  - {type: circle, name: pillar 1, x: -1100, y: 300, r: 150}
  - {type: circle, name: pillar 2, x: 1000, y: -200, r: 200}
  - {type: polygon, name: pallet, points: [[900, 800], [1500, 800], [1500, 1100], [900, 1100]]}
start: {x: -1600, y: -1100, phi: 0}
goal: {x: 1500, y: -1100, phi: 1.5708}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
blend_radius: 1500
