# ODE itself for one test: it raises an ODE message as ODE's solver does (dMessage).
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_ODE REQUIRED IMPORTED_TARGET ode)
add_executable(test_plant_sim test_plant_sim.cpp test_plant_justin.cpp)
target_link_libraries(test_plant_sim PRIVATE rwbc::plant_sim rwbc_test_domain rwbc_test_justin_plant GTest::gtest_main
                                     PkgConfig::TEST_ODE rwbc::warnings)
target_compile_definitions(test_plant_sim PRIVATE ${RWBC_TEST_DEFINITIONS})
gtest_discover_tests(test_plant_sim DISCOVERY_TIMEOUT 60)

# The engine-independent parts of the plant, through their internal headers.
add_executable(test_plant_parts test_plant_parts.cpp)
target_include_directories(test_plant_parts PRIVATE ${PROJECT_SOURCE_DIR}/plant/sim/src)
target_link_libraries(test_plant_parts PRIVATE rwbc::plant_sim GTest::gtest_main rwbc::warnings)
gtest_discover_tests(test_plant_parts DISCOVERY_TIMEOUT 60)

add_test(NAME plant_layers_engine_independent
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_plant_layers.cmake)
set_tests_properties(plant_layers_engine_independent PROPERTIES LABELS "unit;plant")
