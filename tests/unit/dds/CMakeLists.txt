add_executable(test_dds
  test_domain_block.cpp
  test_cdr_check.cpp
  test_enum_names.cpp
  test_latest_value.cpp
  test_loopback_profile.cpp
  test_pubsub.cpp
  test_serialization.cpp
  test_shm_cleanup.cpp
  test_topic_name.cpp
  test_wake_signal.cpp)
target_link_libraries(test_dds PRIVATE rwbc::dds rwbc_test_domain GTest::gtest_main rwbc::warnings)
target_compile_definitions(test_dds PRIVATE ${RWBC_TEST_DEFINITIONS})
# Each test process gets its own DDS domains (see test_domain.hpp); tests in one process run in
# sequence, so discovery of one test never sees another's participants.
gtest_discover_tests(test_dds DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60 LABELS dds)
