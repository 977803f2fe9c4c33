find_package(benchmark REQUIRED)
add_executable(brachio_bench bench_simulation.cc bench_design.cc bench_runtime.cc)
target_link_libraries(brachio_bench PRIVATE brachio::core benchmark::benchmark)
target_compile_options(brachio_bench PRIVATE ${BRACHIO_WARNINGS})
