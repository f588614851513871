find_package(benchmark REQUIRED)

add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE rwbc::plant_sim benchmark::benchmark rwbc::warnings)
target_compile_definitions(bench_plant PRIVATE ${RWBC_TEST_DEFINITIONS})
