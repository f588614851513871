# Defect: excluded_pairs[0][1] names neither a hull nor a link carrying hulls.
hulls:
  - {name: chest, link: torso_link_4, shape: point, point: [0, 0, 0], radius: 0.1}
  - {name: head, link: head_link, shape: point, point: [0, 0, 0], radius: 0.1}
excluded_pairs:
  - [chest, nobody]
