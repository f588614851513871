find_package(GTest REQUIRED)
include(GoogleTest)

# Paths every test may use.
set(RWBC_TEST_DEFINITIONS
  RWBC_CONFIG_DIR="${RWBC_CONFIG_DIR}"
  RWBC_SHARED_DIR="${RWBC_SHARED_DIR}"
  RWBC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

add_subdirectory(support)
add_subdirectory(unit/core)
add_subdirectory(unit/controller)
add_subdirectory(unit/base)
add_subdirectory(unit/config)
add_subdirectory(unit/dds)
add_subdirectory(unit/service)
add_subdirectory(unit/plant)
add_subdirectory(unit/collision)
add_subdirectory(unit/tools)

if(RWBC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
add_subdirectory(closed_loop)
add_subdirectory(integration)
add_subdirectory(unit/plant_process)
add_subdirectory(system)
add_subdirectory(lint)
