add_executable(test_robot_config test_robot_config.cpp)
target_link_libraries(test_robot_config PRIVATE rwbc::config rwbc::core GTest::gtest_main
                                                rwbc::warnings)
target_compile_definitions(test_robot_config PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_robot_config)
