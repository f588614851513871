cmake_minimum_required(VERSION 3.25)
project(rwbc VERSION 0.1.0 DESCRIPTION "Reactive whole-body control as a service" LANGUAGES C CXX)

option(RWBC_BUILD_TESTS "Build the tests" ON)
option(RWBC_BUILD_BENCHMARKS "Build the benchmarks" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# One place for warnings: every target of ours links rwbc::warnings.
add_library(rwbc_warnings INTERFACE)
add_library(rwbc::warnings ALIAS rwbc_warnings)
target_compile_options(rwbc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                               -Wold-style-cast -Wcast-align -Woverloaded-virtual)

# Paths the tests and tools use to find the shipped configuration.
set(RWBC_CONFIG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/config)
# Third-party URDFs for the model tests live outside this repository, in <shared>/models
# (SOURCES.md there names each file's origin and licence).
set(RWBC_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared
    CACHE PATH "Folder whose models/ holds the third-party URDFs of the model tests")
if(RWBC_BUILD_TESTS AND NOT EXISTS ${RWBC_SHARED_DIR}/models/SOURCES.md)
  message(STATUS "RWBC_SHARED_DIR=${RWBC_SHARED_DIR} has no models/SOURCES.md: the tests on "
                 "third-party URDFs (SharedModels.*, Models/*, PlantSimIiwa.*) will skip unless "
                 "RWBC_SHARED_DIR names such a folder when they run.")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
add_subdirectory(idl)

add_subdirectory(service/core)
add_subdirectory(service/config)
add_subdirectory(plant/sim)
add_subdirectory(plant)
add_subdirectory(service)
add_subdirectory(clients)

if(RWBC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(cmake/install.cmake)  # install rules: rwbc-* programs to bin/, config/ to share/rwbc/config
