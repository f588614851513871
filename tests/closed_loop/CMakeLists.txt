# Closed loop in one process: core + plant_sim, no DDS, deterministic.
add_executable(test_plant_gravity_hold test_plant_gravity_hold.cpp)
target_link_libraries(test_plant_gravity_hold
  PRIVATE rwbc::plant_sim rwbc::core rwbc_test_justin_plant GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_plant_gravity_hold PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_plant_gravity_hold DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
add_subdirectory(controller)
add_subdirectory(base)
add_subdirectory(collision)
