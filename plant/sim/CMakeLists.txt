# rwbc::plant_sim — the plant as a library: the Plant interface and its ODE backend (URDF → ODE
# world, actuators, sensors, stepping).
# No DDS and no YAML here (the rwbc-plant process adds both).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(urdfdom REQUIRED)
find_package(tinyxml2 REQUIRED)

# plant.hpp is the interface; plant_factory.cpp picks the backend. Engine-independent:
# plant.cpp, link_groups, steering, command_check, torque_sensor. The ODE backend (PlantSim):
# ode_build.cpp (construction), plant_sim.cpp (stepping), ode_library.cpp.
add_library(rwbc_plant_sim STATIC
  src/command_check.cpp
  src/link_groups.cpp
  src/ode_build.cpp
  src/ode_library.cpp
  src/plant.cpp
  src/plant_factory.cpp
  src/plant_sim.cpp
  src/steering.cpp
  src/torque_sensor.cpp
)
add_library(rwbc::plant_sim ALIAS rwbc_plant_sim)
target_include_directories(rwbc_plant_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rwbc_plant_sim PUBLIC cxx_std_20)
target_link_libraries(rwbc_plant_sim
  PUBLIC Eigen3::Eigen
  PRIVATE PkgConfig::ODE urdfdom::urdfdom_model tinyxml2::tinyxml2 rwbc::warnings)
set_target_properties(rwbc_plant_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
