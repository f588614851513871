# rwbc-model: inspect any URDF with the core's model and algorithms.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

find_package(tinyxml2 REQUIRED)

# rwbc-model init: a starter robot package derived from a URDF (library for its unit tests).
add_library(rwbc_model_init STATIC
  tools/model_init_arms.cpp
  tools/model_init_derive.cpp
  tools/model_init_hulls.cpp
  tools/model_init_urdf.cpp
  tools/model_init_write.cpp)
add_library(rwbc::model_init ALIAS rwbc_model_init)
target_include_directories(rwbc_model_init PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_compile_features(rwbc_model_init PUBLIC cxx_std_20)
target_link_libraries(rwbc_model_init PUBLIC rwbc::core PRIVATE tinyxml2::tinyxml2 rwbc::warnings)

add_executable(rwbc-model tools/rwbc_model.cpp)
target_link_libraries(rwbc-model PRIVATE rwbc::core rwbc::config rwbc::model_init CLI11::CLI11 nlohmann_json::nlohmann_json rwbc::warnings)

# rwbc-service: config loading, msg <-> core converters, the control loop (library for the unit
# tests), and the process.
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)

# The service core (service_core.cpp and its parts: lifecycle, goal tracker, gain book, sensor
# link, loop statistics) has no DDS entities and is tested in process;
# service.cpp is the DDS shell around them.
add_library(rwbc_service STATIC
  src/config.cpp
  src/convert.cpp
  src/gain_book.cpp
  src/gaze.cpp
  src/goal_tracker.cpp
  src/lifecycle.cpp
  src/loop_stats.cpp
  src/sensor_link.cpp
  src/service_core.cpp
  src/service.cpp)
add_library(rwbc::service ALIAS rwbc_service)
target_include_directories(rwbc_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rwbc_service PUBLIC cxx_std_20)
target_link_libraries(rwbc_service
  PUBLIC rwbc::core rwbc::config rwbc::dds
  PRIVATE rwbc::yaml spdlog::spdlog rwbc::warnings)

add_executable(rwbc-service main.cpp)
target_link_libraries(rwbc-service PRIVATE rwbc::service spdlog::spdlog CLI11::CLI11 rwbc::warnings)
target_compile_definitions(rwbc-service PRIVATE RWBC_CONFIG_DIR="${RWBC_CONFIG_DIR}")
