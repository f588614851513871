# Defect: hulls[0] has a key the schema does not know ("colour").
hulls:
  - {name: chest, link: torso_link_4, shape: point, point: [0, 0, 0], radius: 0.1, colour: red}
