# Gains of the baxter package: the parameter table's defaults (service/core/include/rwbc/core/
# common/params.hpp, docs/configuration.md) except where listed.
cartesian: {}
