# rwbc-plant: plant_sim + DDS (real-time or lock-step clock). The loop, the YAML loader and the
# message conversions live in rwbc_plant_node so tests and benchmarks can link them.
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)

add_library(rwbc_plant_node STATIC
  src/bridge.cpp
  src/disturbance_schedule.cpp
  src/plant_node.cpp
  src/plant_yaml.cpp)
add_library(rwbc::plant_node ALIAS rwbc_plant_node)
target_include_directories(rwbc_plant_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(rwbc_plant_node PUBLIC cxx_std_20)
target_link_libraries(rwbc_plant_node
  PUBLIC rwbc::plant_sim rwbc::dds rwbc::yaml
  PUBLIC rwbc::config
  PRIVATE spdlog::spdlog rwbc::warnings)

add_executable(rwbc-plant main.cpp)
target_link_libraries(rwbc-plant PRIVATE rwbc::plant_node spdlog::spdlog CLI11::CLI11 rwbc::warnings)
target_compile_definitions(rwbc-plant PRIVATE RWBC_CONFIG_DIR="${RWBC_CONFIG_DIR}")
