find_package(benchmark REQUIRED)

add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE rwbc::plant_sim rwbc_test_justin_plant benchmark::benchmark rwbc::warnings)
target_compile_definitions(bench_plant PRIVATE ${RWBC_TEST_DEFINITIONS})

find_package(mujoco REQUIRED)
find_package(tinyxml2 REQUIRED)
add_executable(bench_dynamics bench_dynamics.cpp)
target_link_libraries(bench_dynamics PRIVATE rwbc::core mujoco::mujoco tinyxml2::tinyxml2 benchmark::benchmark rwbc::warnings)
target_compile_definitions(bench_dynamics PRIVATE ${RWBC_TEST_DEFINITIONS})

# The rwbc-plant process over DDS: lock-step real-time factor, round trip vs a bare Fast DDS echo.
add_executable(bench_plant_dds bench_plant_dds.cpp)
target_link_libraries(bench_plant_dds PRIVATE rwbc::dds rwbc_test_domain rwbc::warnings)
target_compile_definitions(bench_plant_dds PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>")
add_dependencies(bench_plant_dds rwbc-plant)

# Self-collision stage vs a brute-force FCL sweep (issue 5).
add_executable(bench_collision bench_collision.cpp)
target_link_libraries(bench_collision PRIVATE rwbc::core rwbc::config rwbc_test_fcl rwbc::warnings)
target_compile_definitions(bench_collision PRIVATE ${RWBC_TEST_DEFINITIONS})

add_executable(bench_controller bench_controller.cpp)
target_link_libraries(bench_controller PRIVATE rwbc::core rwbc::config mujoco::mujoco tinyxml2::tinyxml2 rwbc::warnings)
target_compile_definitions(bench_controller PRIVATE ${RWBC_TEST_DEFINITIONS})

# The whole loop with the real processes (issue 6): plant -> service -> plant in lock-step vs a
# bare Fast DDS echo, and a real-time 1 kHz run (share of steps answered in time, compute time).
# bench_e2e.cpp runs the parts; e2e/ holds what it sees of the processes (observe), starting them
# and recording a run (run), figures and checks from a run (evaluate) and the printed report.
add_executable(bench_e2e bench_e2e.cpp e2e/observe.cpp e2e/run.cpp e2e/evaluate.cpp
  e2e/report.cpp)
target_include_directories(bench_e2e PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_e2e PRIVATE rwbc::dds rwbc_test_domain rwbc::warnings)
target_compile_definitions(bench_e2e PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>" RWBC_SERVICE_EXE="$<TARGET_FILE:rwbc-service>")
add_dependencies(bench_e2e rwbc-plant rwbc-service)
# Smoke run: behaviour only (every lock-step step answered, samples counted, torque commands in
# real time); --check never judges a time.
add_test(NAME bench.e2e_smoke
  COMMAND bench_e2e --steps 2000 --realtime 3 --echo-samples 500 --domain auto --check)
set_tests_properties(bench.e2e_smoke PROPERTIES LABELS bench TIMEOUT 600)
# The same loop on config/dds/loopback-shm.xml (shared memory and data sharing), the opt-in
# profile: plant, service and the bench's own endpoints all on it, no kill.
add_test(NAME bench.e2e_smoke_shm
  COMMAND bench_e2e --shm --steps 2000 --realtime 3 --echo-samples 500 --domain auto --check)
set_tests_properties(bench.e2e_smoke_shm PROPERTIES LABELS bench TIMEOUT 600)

# The check before decoding (CheckCdr) against the generated decoder alone.
add_executable(bench_cdr_check bench_cdr_check.cpp)
target_link_libraries(bench_cdr_check PRIVATE rwbc::dds rwbc_test_domain benchmark::benchmark
  rwbc::warnings)
