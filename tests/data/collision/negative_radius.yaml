# Defect: hulls[3].radius is negative.
hulls:
  - {name: a, link: torso_link_4, shape: point, point: [0, 0, 0], radius: 0.1}
  - {name: b, link: head_link, shape: point, point: [0, 0, 0], radius: 0.1}
  - {name: c, link: base_link, shape: point, point: [0, 0, 0.1], radius: 0.1}
  - {name: d, link: right_arm_link_4, shape: segment, points: [[0, 0, 0], [0, 0.2, 0]], radius: -0.1}
