# The thesis' lab (DIGEST 2, 7): the field of view of one overhead camera, the
# vehicle centre limited to the square of the four calibration markers, one
# virtual obstacle typed in by the user. The vehicle (550 mm) barely fits: the
# detour passes between the obstacle and the upper border.
name: thesis-lab
workspace: {xmin: -525, xmax: 525, ymin: -350, ymax: 350}
vehicle_radius: 275
obstacles:
  - {type: circle, x: 0, y: -250, r: 30, name: virtual obstacle}
start: {x: -400, y: -200, phi: 0}
goal: {x: 400, y: -200, phi: 1.5708}
limits: {v: 150, a: 100, omega: 3.0, alpha: 2.5}
blend_radius: 1000
safety_margin: 10
