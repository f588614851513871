# Integration tests: the real rwbc-plant process over DDS (loopback profile, one domain per test).
add_executable(test_plant_process test_plant_process.cpp)
target_link_libraries(test_plant_process PRIVATE rwbc::dds rwbc_test_domain GTest::gtest_main
  rwbc::warnings)
target_compile_definitions(test_plant_process PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>")
add_dependencies(test_plant_process rwbc-plant)
gtest_discover_tests(test_plant_process DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 120 LABELS integration)

# The command-line clients (clients/).
add_subdirectory(clients)

# rwbc-service with the real plant (tests/integration/service).
add_subdirectory(service)
