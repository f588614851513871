# No hulls yet: self-collision of a single arm is left to the end stops (see docs/robots.md).
activation_distance: 0.15  # m, d0 of control law §5
hulls: []
