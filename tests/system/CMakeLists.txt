# System tests: the shipped image, built and run for real with podman (see container_test.sh).
# Needs root, podman, runc and debootstrap (docker/install-deps.sh) and the Debian mirror; takes
# about 10-25 minutes on a fresh machine, most of it compiling the project inside the image.
# Part of the release test preset (the CI command); RUN_SERIAL keeps the image build from
# competing with the timing-sensitive multi-process tests. Skip it with `ctest --preset quick`.
set(rwbc_container_test_args ${PROJECT_SOURCE_DIR})
if(TARGET rwbc-echo)
  # The host's own rwbc-echo also checks that it sees the plant container.
  list(APPEND rwbc_container_test_args $<TARGET_FILE_DIR:rwbc-echo>)
endif()
add_test(NAME container_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/container_test.sh ${rwbc_container_test_args})
set_tests_properties(container_test PROPERTIES
  LABELS "container;system"
  RUN_SERIAL TRUE
  TIMEOUT 2700)
