add_executable(test_service_units test_convert.cpp test_service_config.cpp test_service_core.cpp
                                  test_service_parts.cpp)
target_link_libraries(test_service_units PRIVATE rwbc::service rwbc_test_justin rwbc_test_support rwbc::core
                                                 GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_service_units PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_service_units)
