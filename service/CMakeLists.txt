# rwbc-model: inspect any URDF with the core's model and algorithms.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_executable(rwbc-model tools/rwbc_model.cpp)
target_link_libraries(rwbc-model PRIVATE rwbc::core rwbc::config CLI11::CLI11 nlohmann_json::nlohmann_json rwbc::warnings)
