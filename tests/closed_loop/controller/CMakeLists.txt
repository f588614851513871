# Paper figures with the whole-body controller on the ODE plant (one process, no DDS).
add_executable(test_controller_closed_loop test_fig14_step.cpp test_paper_figures.cpp
  test_passivity_plant.cpp test_determinism.cpp)
target_link_libraries(test_controller_closed_loop
  PRIVATE rwbc::plant_sim rwbc::core rwbc_test_justin_plant GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_controller_closed_loop PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test_output")
gtest_discover_tests(test_controller_closed_loop DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS "closed_loop;controller")

# Fig. 16 as the service runs it: its start pose and collision model, 6 s cubic each way.
add_executable(test_fig16_service_closed_loop test_fig16_service.cpp)
target_link_libraries(test_fig16_service_closed_loop
  PRIVATE rwbc::plant_sim rwbc::core rwbc_test_justin_plant GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_fig16_service_closed_loop PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test_output")
gtest_discover_tests(test_fig16_service_closed_loop DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS "closed_loop;controller")

# The shipped set-up holding still with the command one and two steps late (real time).
add_executable(test_command_delay_closed_loop test_command_delay.cpp)
target_link_libraries(test_command_delay_closed_loop
  PRIVATE rwbc::plant_sim rwbc::core rwbc_test_justin_plant GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_command_delay_closed_loop PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_command_delay_closed_loop DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS "closed_loop;controller")
