# Defect: hulls[1].link names a link that justin.urdf does not have.
activation_distance: 0.15
hulls:
  - {name: chest, link: torso_link_4, shape: point, point: [0.1, 0.0, 0.0], radius: 0.1}
  - {name: ghost, link: foo, shape: point, point: [0, 0, 0], radius: 0.05}
