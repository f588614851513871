# Defect: hulls[0] (a convex point set) has no points.
hulls:
  - {name: palm, link: right_hand_link, shape: points, points: [], radius: 0.01}
