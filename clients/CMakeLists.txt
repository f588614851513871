# Command-line clients of rwbc-service and rwbc-plant (public topics only), the Cyclone DDS
# interop client and the scenario runner.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(rwbc_clients_common STATIC
  common/src/common.cpp
  common/src/topic_table.cpp)
add_library(rwbc::clients_common ALIAS rwbc_clients_common)
target_include_directories(rwbc_clients_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common/include)
target_compile_features(rwbc_clients_common PUBLIC cxx_std_20)
target_link_libraries(rwbc_clients_common
  PUBLIC rwbc::dds nlohmann_json::nlohmann_json CLI11::CLI11
  PRIVATE rwbc::warnings)

foreach(tool IN ITEMS goal gains cmd echo record push)
  add_executable(rwbc-${tool} tools/rwbc_${tool}.cpp)
  target_link_libraries(rwbc-${tool} PRIVATE rwbc::clients_common rwbc::warnings)
endforeach()

# Removes the /dev/shm files of killed Fast DDS processes (no DDS participant of its own).
add_executable(rwbc-shm-clean tools/rwbc_shm_clean.cpp)
target_link_libraries(rwbc-shm-clean PRIVATE rwbc::clients_common rwbc::warnings)

# Client tools the tests and the scenario runner need, in one target.
add_custom_target(rwbc_clients)
add_dependencies(rwbc_clients rwbc-goal rwbc-gains rwbc-cmd rwbc-echo rwbc-record rwbc-push
                 rwbc-shm-clean)

add_subdirectory(cyclone)
