# rwbc::config — YAML robot configuration (model.yaml, collision.yaml) → typed core structs.
# yaml-cpp stays private: nothing that includes these headers sees YAML.
find_package(yaml-cpp REQUIRED)

add_library(rwbc_config STATIC src/robot_config.cpp)
add_library(rwbc::config ALIAS rwbc_config)
target_include_directories(rwbc_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rwbc_config PUBLIC cxx_std_20)
target_link_libraries(rwbc_config
  PUBLIC rwbc::core
  PRIVATE yaml-cpp rwbc::warnings)
set_target_properties(rwbc_config PROPERTIES POSITION_INDEPENDENT_CODE ON)
