# rwbc-service against the real rwbc-plant, both as child processes over DDS (loopback).
add_executable(test_service_integration test_service.cpp)
target_link_libraries(test_service_integration PRIVATE rwbc::dds rwbc_test_domain GTest::gtest_main
  Eigen3::Eigen rwbc::warnings)
target_compile_definitions(test_service_integration PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>"
  RWBC_SERVICE_EXE="$<TARGET_FILE:rwbc-service>")
add_dependencies(test_service_integration rwbc-plant rwbc-service)
gtest_discover_tests(test_service_integration
  PROPERTIES LABELS integration TIMEOUT 240
  DISCOVERY_TIMEOUT 30)

# Repeated goals and commands (clients re-send an unanswered request): same processes. Links
# rwbc::service only for its header rwbc/service/repeats.hpp (the repeat key, unit-tested here).
add_executable(test_service_resend test_service_resend.cpp)
target_link_libraries(test_service_resend PRIVATE rwbc::service rwbc::dds rwbc_test_domain
  GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_service_resend PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>"
  RWBC_SERVICE_EXE="$<TARGET_FILE:rwbc-service>")
add_dependencies(test_service_resend rwbc-plant rwbc-service)
gtest_discover_tests(test_service_resend
  PROPERTIES LABELS integration TIMEOUT 300
  DISCOVERY_TIMEOUT 30)

# Spoiled samples on every input topic of the service, the plant and rwbc-echo (issue: one
# malformed sample aborted the service).
add_executable(test_wire_fuzz test_wire_fuzz.cpp)
target_link_libraries(test_wire_fuzz PRIVATE rwbc::dds rwbc_test_domain GTest::gtest_main
  rwbc::warnings)
target_compile_definitions(test_wire_fuzz PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>"
  RWBC_SERVICE_EXE="$<TARGET_FILE:rwbc-service>"
  RWBC_ECHO_EXE="$<TARGET_FILE:rwbc-echo>")
add_dependencies(test_wire_fuzz rwbc-plant rwbc-service rwbc-echo)
gtest_discover_tests(test_wire_fuzz
  PROPERTIES LABELS integration TIMEOUT 300
  DISCOVERY_TIMEOUT 30)

# The safety tasks against goals into the robot's own hulls and into the table.
add_executable(test_safety test_safety.cpp)
target_link_libraries(test_safety PRIVATE rwbc::dds rwbc_test_domain GTest::gtest_main
  rwbc::warnings)
target_compile_definitions(test_safety PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>"
  RWBC_SERVICE_EXE="$<TARGET_FILE:rwbc-service>")
add_dependencies(test_safety rwbc-plant rwbc-service)
gtest_discover_tests(test_safety PROPERTIES LABELS integration TIMEOUT 300 DISCOVERY_TIMEOUT 30)

# Robot packages other than Justin's (config/robots/<name>, URDFs from RWBC_SHARED_DIR).
add_executable(test_robot_packages test_robot_packages.cpp)
target_link_libraries(test_robot_packages PRIVATE rwbc::dds rwbc_test_domain GTest::gtest_main
  rwbc::warnings)
target_compile_definitions(test_robot_packages PRIVATE ${RWBC_TEST_DEFINITIONS}
  RWBC_PLANT_EXE="$<TARGET_FILE:rwbc-plant>"
  RWBC_SERVICE_EXE="$<TARGET_FILE:rwbc-service>")
add_dependencies(test_robot_packages rwbc-plant rwbc-service)
gtest_discover_tests(test_robot_packages
  PROPERTIES LABELS integration TIMEOUT 300
  DISCOVERY_TIMEOUT 30)
