# Integration tests of the command-line clients (clients/): real processes over DDS, loopback
# profile, one domain per test. The driver (client_tests.py) skips (exit 77) what needs
# rwbc-service until that program is built.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(_driver ${CMAKE_CURRENT_SOURCE_DIR}/client_tests.py)
# Each test takes its domain from a block no other test on the host holds (client_tests.py, as
# tests/support/test_domain_block.hpp does for C++) plus its own offset.
set(_offset 0)
foreach(test IN ITEMS help bad_args push_moves_link cyclone_to_fastdds goal cyclone_goal record
                      scenario shm_clean)
  add_test(NAME clients.${test}
           COMMAND ${Python3_EXECUTABLE} ${_driver} ${test}
                   --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --config ${RWBC_CONFIG_DIR}
                   --domain-offset ${_offset})
  set_tests_properties(clients.${test} PROPERTIES
    LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 600)
  math(EXPR _offset "${_offset} + 1")
endforeach()
set_tests_properties(clients.help clients.bad_args PROPERTIES TIMEOUT 120)
