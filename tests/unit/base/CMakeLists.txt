# Steered-wheel base: wheel kinematics, ICR repulsion, leg repulsion (control law §7).
add_executable(test_mobile_base test_mobile_base.cpp)
target_compile_definitions(test_mobile_base PRIVATE ${RWBC_TEST_DEFINITIONS})
target_link_libraries(test_mobile_base
  PRIVATE rwbc::core rwbc_test_justin rwbc_test_support GTest::gtest_main rwbc::warnings)
gtest_discover_tests(test_mobile_base PROPERTIES LABELS "unit;base")
