# Gains of the panda package: the parameter table's defaults (service/core/include/rwbc/core/
# common/params.hpp, docs/configuration.md) except where listed.
cartesian: {}

# d0 0.05 m rather than the default 0.15 m: at 0.15 m the hulls of collision.yaml (from the URDF's
# collision spheres, two joints apart) were within d0 at the start pose, and their repulsion moved
# the held TCP under gravity by 1.7 mm (iiwa14) and 23 mm (panda) in FixedBasePackageTest.
self_collision: {activation_distance: 0.05}
