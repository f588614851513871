# No hulls yet: the arms' self-collision is not avoided (see docs/robots.md).
activation_distance: 0.15  # m, d0 of control law §5
hulls: []
