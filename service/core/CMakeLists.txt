# rwbc::core — the controller as plain math. Never links the DDS, YAML or physics libraries
# (tests/unit/core/check_core_deps.cmake fails the build if it does).
find_package(urdfdom REQUIRED)
find_package(tinyxml2 REQUIRED)

add_library(rwbc_core
  src/model.cpp
  src/algorithms.cpp
  src/collision_model.cpp
  src/params.cpp
  src/task_table.cpp
  src/damping.cpp
  src/trajectory.cpp
  src/projection.cpp
  src/base_pose_task.cpp
  src/gravity_task.cpp
  src/joint_limit_task.cpp
  src/joint_posture_task.cpp
  src/manipulability_task.cpp
  src/spatial_impedance_task.cpp
  src/com_task.cpp
  src/controller.cpp
  src/mobile_base.cpp
  src/collision.cpp
)
add_library(rwbc::core ALIAS rwbc_core)
target_include_directories(rwbc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rwbc_core PUBLIC cxx_std_20)
target_link_libraries(rwbc_core
  PUBLIC Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 rwbc::warnings)
set_target_properties(rwbc_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
