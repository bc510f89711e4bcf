# Issue 16's short move with a large turn: 0.88 m at up to 200 mm/s while the
# heading turns 3.06 rad (the tests drive it there and back: both directions),
# the shipped scenes' limits, the kit's sonars (so the heading swings across
# their blind sectors on top of the planned turn). Before the turn gave way to
# the translation when the wheels could not give both, it tracked at RMS 5-8 mm.
name: turn-and-translate
workspace: {xmin: -1900, xmax: 1900, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
start: {x: -157, y: 410, phi: 0.9430}
goal: {x: 157, y: -410, phi: -2.2834}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
