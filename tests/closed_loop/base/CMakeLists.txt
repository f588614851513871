# Paper Figs. 11–13: ICR and leg repulsion on the ODE plant's steered wheels (base only).
add_executable(test_base_closed_loop test_fig11_13_icr.cpp)
target_link_libraries(test_base_closed_loop
  PRIVATE rwbc::plant_sim rwbc::core rwbc_test_justin_plant GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_base_closed_loop PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_base_closed_loop DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 LABELS "closed_loop;base")
