# rwbc::yaml — the one YAML key-path helper of every configuration parser (service and plant).
find_package(yaml-cpp REQUIRED)

add_library(rwbc_yaml STATIC src/yaml_node.cpp)
add_library(rwbc::yaml ALIAS rwbc_yaml)
target_include_directories(rwbc_yaml PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rwbc_yaml PUBLIC cxx_std_20)
target_link_libraries(rwbc_yaml PUBLIC yaml-cpp PRIVATE rwbc::warnings)
set_target_properties(rwbc_yaml PROPERTIES POSITION_INDEPENDENT_CODE ON)

# rwbc::config — YAML robot configuration (model.yaml, collision.yaml) → typed core structs.
# yaml-cpp stays private: nothing that includes robot_config.hpp sees YAML.
add_library(rwbc_config STATIC src/robot_config.cpp)
add_library(rwbc::config ALIAS rwbc_config)
target_include_directories(rwbc_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rwbc_config PUBLIC cxx_std_20)
target_link_libraries(rwbc_config
  PUBLIC rwbc::core
  PRIVATE rwbc::yaml rwbc::warnings)
set_target_properties(rwbc_config PROPERTIES POSITION_INDEPENDENT_CODE ON)
