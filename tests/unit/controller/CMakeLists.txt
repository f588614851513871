add_executable(test_controller
  test_params.cpp
  test_task_table.cpp
  test_damping.cpp
  test_trajectory.cpp
  test_projection.cpp
  test_controller.cpp
  test_passivity.cpp
  test_com_task.cpp)
target_compile_definitions(test_controller PRIVATE ${RWBC_TEST_DEFINITIONS})
target_link_libraries(test_controller PRIVATE rwbc::core rwbc_test_justin rwbc_test_support GTest::gtest_main rwbc::warnings)
gtest_discover_tests(test_controller PROPERTIES LABELS "unit;controller")
