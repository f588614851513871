# Shared test utilities. Linking rwbc_test_support makes every heap allocation of the test
# binary countable (see alloc_guard.cpp for how, and the ASan caveat).
add_library(rwbc_test_support STATIC alloc_guard.cpp)
target_include_directories(rwbc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwbc_test_support PRIVATE rwbc::warnings)

# The DDS domain ids of a test process, each block held by one test at a time on the host
# (test_domain_block.hpp). Header only.
add_library(rwbc_test_domain INTERFACE)
target_include_directories(rwbc_test_domain INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# Justin's configuration as the service reads it (justin_config.hpp). Header only.
add_library(rwbc_test_justin INTERFACE)
target_include_directories(rwbc_test_justin INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwbc_test_justin INTERFACE rwbc::config)

# FCL 0.7 reference distances for rwbc's hulls (fcl_reference.hpp): tests and the benchmark only.
find_package(fcl 0.7 REQUIRED)
add_library(rwbc_test_fcl STATIC fcl_reference.cpp)
target_include_directories(rwbc_test_fcl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwbc_test_fcl PUBLIC rwbc::core PRIVATE fcl rwbc::warnings)

# Justin's robot on a bare plant, from model.yaml (justin_plant.hpp). Header only.
add_library(rwbc_test_justin_plant INTERFACE)
target_include_directories(rwbc_test_justin_plant INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwbc_test_justin_plant INTERFACE rwbc_test_justin rwbc::plant_node)
