add_executable(test_plant_sim test_plant_sim.cpp test_plant_justin.cpp)
target_link_libraries(test_plant_sim PRIVATE rwbc::plant_sim rwbc_test_domain GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_plant_sim PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_plant_sim DISCOVERY_TIMEOUT 60)
