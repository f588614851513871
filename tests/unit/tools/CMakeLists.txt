# rwbc-model init: the generated packages load with the service's and plant's loaders and match
# the shipped ones (third-party URDFs from RWBC_SHARED_DIR, skipped without them).
add_executable(test_model_init test_model_init.cpp)
target_compile_definitions(test_model_init PRIVATE ${RWBC_TEST_DEFINITIONS})
target_link_libraries(test_model_init PRIVATE rwbc::model_init rwbc::service rwbc::plant_node
                                              rwbc_test_domain GTest::gtest_main rwbc::warnings)
gtest_discover_tests(test_model_init PROPERTIES LABELS "unit")

# The command line: a TCP frame the URDF does not have fails naming it.
add_test(NAME rwbc_model_init_rejects_unknown_tcp_frame
  COMMAND rwbc-model init ${RWBC_CONFIG_DIR}/robots/justin/justin.urdf
          --out ${CMAKE_CURRENT_BINARY_DIR}/bad_tcp --tcp right=no_such_frame)
set_tests_properties(rwbc_model_init_rejects_unknown_tcp_frame PROPERTIES LABELS "unit"
  PASS_REGULAR_EXPRESSION "rwbc-model init: --tcp right=no_such_frame: no link 'no_such_frame'")
