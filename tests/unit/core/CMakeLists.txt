find_package(mujoco REQUIRED)
find_package(tinyxml2 REQUIRED)

add_executable(test_core test_model.cpp test_dynamics.cpp)
target_compile_definitions(test_core PRIVATE ${RWBC_TEST_DEFINITIONS})
target_link_libraries(test_core PRIVATE rwbc::core rwbc_test_support GTest::gtest_main rwbc::warnings)
gtest_discover_tests(test_core PROPERTIES LABELS "unit;core")

add_executable(test_core_mujoco test_mujoco_oracle.cpp)
target_compile_definitions(test_core_mujoco PRIVATE ${RWBC_TEST_DEFINITIONS})
target_link_libraries(test_core_mujoco PRIVATE rwbc::core rwbc_test_domain mujoco::mujoco tinyxml2::tinyxml2 GTest::gtest_main rwbc::warnings)
gtest_discover_tests(test_core_mujoco PROPERTIES LABELS "unit;core;oracle")

# rwbc::core must never depend on DDS, YAML or ODE (docs/architecture.md): checked on its link
# closure.
add_test(NAME core_has_no_middleware_dependencies
  COMMAND ${CMAKE_COMMAND} -DCORE_LIB=$<TARGET_FILE:rwbc_core>
          -DDEPS="$<TARGET_PROPERTY:rwbc_core,LINK_LIBRARIES>;$<TARGET_PROPERTY:rwbc_core,INTERFACE_LINK_LIBRARIES>"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_core_deps.cmake)
set_tests_properties(core_has_no_middleware_dependencies PROPERTIES LABELS "unit;core")

# rwbc-model on the shipped Justin configuration, and a clear failure on a bad URDF.
add_test(NAME rwbc_model_json_justin
  COMMAND rwbc-model ${RWBC_CONFIG_DIR}/robots/justin/justin.urdf
          --model ${RWBC_CONFIG_DIR}/robots/justin/model.yaml --json)
set_tests_properties(rwbc_model_json_justin PROPERTIES LABELS "unit;core"
  PASS_REGULAR_EXPRESSION "\"dof\": 46")
add_test(NAME rwbc_model_summary_justin
  COMMAND rwbc-model ${RWBC_CONFIG_DIR}/robots/justin/justin.urdf
          --model ${RWBC_CONFIG_DIR}/robots/justin/model.yaml
          --collision ${RWBC_CONFIG_DIR}/robots/justin/collision.yaml)
set_tests_properties(rwbc_model_summary_justin PROPERTIES LABELS "unit;core"
  PASS_REGULAR_EXPRESSION "46 DOF.*torso_joint_4 = .*28 sphere-swept hulls")
add_test(NAME rwbc_model_rejects_floating_joint
  COMMAND rwbc-model ${CMAKE_SOURCE_DIR}/tests/data/urdf/floating_joint.urdf)
set_tests_properties(rwbc_model_rejects_floating_joint PROPERTIES LABELS "unit;core"
  PASS_REGULAR_EXPRESSION "rwbc-model: .*floating")
