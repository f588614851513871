# Source checks: every C/C++ file as clang-format writes it; no production function longer than
# about a screen (80 lines); rwbc::core's files include only their own layer and those below; no
# source file outside config/robots and tests names a joint or link of a shipped robot.
add_test(NAME lint.clang_format
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
add_test(NAME lint.function_size
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_function_size.sh ${PROJECT_SOURCE_DIR}
          ${PROJECT_BINARY_DIR} 80)
add_test(NAME lint.core_layers
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_core_layers.sh ${PROJECT_SOURCE_DIR})
add_test(NAME lint.robot_names
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_robot_names.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(lint.clang_format lint.function_size lint.core_layers lint.robot_names PROPERTIES LABELS "lint")
