# Distances, culling, distance Jacobians and the collision tasks (control law §5, §6).
add_executable(test_collision test_collision.cpp)
target_compile_definitions(test_collision PRIVATE ${RWBC_TEST_DEFINITIONS})
target_link_libraries(test_collision
  PRIVATE rwbc::core rwbc_test_justin rwbc_test_support rwbc_test_fcl GTest::gtest_main
          rwbc::warnings)
gtest_discover_tests(test_collision DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS "unit;collision")
