# Holdout (2026-12-25): a barrier across the whole hall appears at 5 s; the sonars see it one
# arc at a time, so each plan tries its unseen part. Before progress counted as coming nearer the
# goal, detours up and down it restarted the blocked timeout: 42-149 s to "blocked" (timeout 30).
name: holdout-never-opens-wall
workspace: {xmin: -2500, xmax: 2500, ymin: -1500, ymax: 1500}
vehicle_radius: 275
obstacles: []
dynamic_obstacles:
  - {type: polygon, name: barrier, points: [[400, -1500], [600, -1500], [600, 1500], [400, 1500]], appear: 5}
start: {x: -2000, y: -800, phi: 0}
goal: {x: 2000, y: 800, phi: 0}
limits: {v: 200, a: 150, omega: 3.0, alpha: 2.5}
