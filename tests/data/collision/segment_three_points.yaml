# Defect: hulls[0] is a segment with three points.
hulls:
  - {name: arm, link: right_arm_link_2, shape: segment, points: [[0, 0, 0], [0, 0.1, 0], [0, 0.2, 0]], radius: 0.07}
