find_package(benchmark REQUIRED)

add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE rwbc::plant_sim benchmark::benchmark rwbc::warnings)
target_compile_definitions(bench_plant PRIVATE ${RWBC_TEST_DEFINITIONS})

find_package(mujoco REQUIRED)
find_package(tinyxml2 REQUIRED)
add_executable(bench_dynamics bench_dynamics.cpp)
target_link_libraries(bench_dynamics PRIVATE rwbc::core mujoco::mujoco tinyxml2::tinyxml2 benchmark::benchmark rwbc::warnings)
target_compile_definitions(bench_dynamics PRIVATE ${RWBC_TEST_DEFINITIONS})

# The rwbc-plant process over DDS: lock-step real-time factor, round trip vs a bare Fast DDS echo.
add_executable(bench_plant_dds bench_plant_dds.cpp)
target_link_libraries(bench_plant_dds PRIVATE rwbc::dds rwbc::warnings)
target_compile_definitions(bench_plant_dds PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>")
add_dependencies(bench_plant_dds rwbc-plant)

# Self-collision stage vs a brute-force FCL sweep (issue 5).
add_executable(bench_collision bench_collision.cpp)
target_link_libraries(bench_collision PRIVATE rwbc::core rwbc::config rwbc::warnings)
target_compile_definitions(bench_collision PRIVATE ${RWBC_TEST_DEFINITIONS})

add_executable(bench_controller bench_controller.cpp)
target_link_libraries(bench_controller PRIVATE rwbc::core rwbc::config mujoco::mujoco tinyxml2::tinyxml2 rwbc::warnings)
target_compile_definitions(bench_controller PRIVATE ${RWBC_TEST_DEFINITIONS})
