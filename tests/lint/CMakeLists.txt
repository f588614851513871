# Source checks: every C/C++ file as clang-format writes it; no production function longer than
# about a screen (80 lines).
add_test(NAME lint.clang_format
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
add_test(NAME lint.function_size
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_function_size.sh ${PROJECT_SOURCE_DIR}
          ${PROJECT_BINARY_DIR} 80)
set_tests_properties(lint.clang_format lint.function_size PROPERTIES LABELS "lint")
