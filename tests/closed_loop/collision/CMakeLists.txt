# Paper Fig. 7: self-collision avoidance in gravity-compensation mode on the ODE plant.
add_executable(test_collision_closed_loop test_fig7_collision.cpp)
target_include_directories(test_collision_closed_loop PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../unit/collision)
target_link_libraries(test_collision_closed_loop
  PRIVATE rwbc::plant_sim rwbc::core rwbc_test_justin_plant GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_collision_closed_loop PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_collision_closed_loop DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS "closed_loop;collision")

# Paper Fig. 18: reach over a table (world box + controller obstacle); a sphere driven into the base.
add_executable(test_fig18_closed_loop test_fig18_table_reach.cpp)
target_include_directories(test_fig18_closed_loop PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../unit/collision)
target_link_libraries(test_fig18_closed_loop
  PRIVATE rwbc::plant_sim rwbc::core rwbc_test_justin_plant GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_fig18_closed_loop PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_fig18_closed_loop DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS "closed_loop;collision")
