# Defect: hulls[0].radius is a string, not a number.
hulls:
  - {name: chest, link: torso_link_4, shape: point, point: [0, 0, 0], radius: big}
