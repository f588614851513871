# rwbc-plant's own code without DDS traffic: plant.yaml loader and message conversions.
add_executable(test_plant_process_unit test_plant_yaml.cpp test_bridge.cpp
  test_disturbance_schedule.cpp)
target_link_libraries(test_plant_process_unit PRIVATE rwbc::plant_node GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_plant_process_unit PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_plant_process_unit DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60 LABELS plant)
