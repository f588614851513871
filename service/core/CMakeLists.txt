# rwbc::core — the controller as plain math. Never links the DDS, YAML or physics libraries
# (tests/unit/core/check_core_deps.cmake fails the build if it does).
find_package(urdfdom REQUIRED)
find_package(tinyxml2 REQUIRED)

add_library(rwbc_core
  src/model/model.cpp
  src/model/algorithms.cpp
  src/common/params.cpp
  src/common/damping.cpp
  src/common/trajectory.cpp
  src/common/projection.cpp
  src/tasks/gravity_task.cpp
  src/tasks/spatial_impedance_task.cpp
  src/tasks/base_pose_task.cpp
  src/tasks/joint_posture_task.cpp
  src/tasks/joint_limit_task.cpp
  src/tasks/manipulability_task.cpp
  src/tasks/com_task.cpp
  src/collision/collision_model.cpp
  src/collision/collision.cpp
  src/base/mobile_base.cpp
  src/controller/task_table.cpp
  src/controller/controller.cpp
)
add_library(rwbc::core ALIAS rwbc_core)
target_include_directories(rwbc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rwbc_core PUBLIC cxx_std_20)
target_link_libraries(rwbc_core
  PUBLIC Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 rwbc::warnings)
set_target_properties(rwbc_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
