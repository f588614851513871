# Fails if an engine-independent part of the plant includes ODE or the ODE backend, or if the
# plant process (bridge, node) includes the ODE backend instead of the Plant interface.
set(engine_free
  plant/sim/include/rwbc/plant_sim/plant.hpp
  plant/sim/include/rwbc/plant_sim/plant_config.hpp
  plant/sim/src/plant.cpp
  plant/sim/src/text.hpp
  plant/sim/src/command_check.hpp
  plant/sim/src/command_check.cpp
  plant/sim/src/link_groups.hpp
  plant/sim/src/link_groups.cpp
  plant/sim/src/steering.hpp
  plant/sim/src/steering.cpp
  plant/sim/src/torque_sensor.hpp
  plant/sim/src/torque_sensor.cpp)
foreach(file IN LISTS engine_free)
  file(READ ${SOURCE_DIR}/${file} text)
  if(text MATCHES "#include [<\"](ode/|ode_|rwbc/plant_sim/plant_sim\\.hpp|urdf|tinyxml)")
    message(FATAL_ERROR "${file} includes '${CMAKE_MATCH_1}': it must stay engine-independent")
  endif()
endforeach()
file(GLOB process_files ${SOURCE_DIR}/plant/src/*.cpp ${SOURCE_DIR}/plant/src/*.hpp
     ${SOURCE_DIR}/plant/main.cpp)
foreach(file IN LISTS process_files)
  file(READ ${file} text)
  if(text MATCHES "#include [<\"](ode/|rwbc/plant_sim/plant_sim\\.hpp)")
    message(FATAL_ERROR "${file} includes '${CMAKE_MATCH_1}': use rwbc/plant_sim/plant.hpp")
  endif()
endforeach()
message(STATUS "plant layers: engine-independent parts and the plant process see only Plant")
