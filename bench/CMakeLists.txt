find_package(benchmark REQUIRED)
add_executable(brachio_bench bench_simulation.cc bench_design.cc bench_runtime.cc)
target_link_libraries(brachio_bench PRIVATE brachio::core benchmark::benchmark)
target_compile_options(brachio_bench PRIVATE ${BRACHIO_WARNINGS})
target_compile_definitions(brachio_bench PRIVATE ${BRACHIO_DEFINITIONS})
# The simulation benchmarks call the library's internal hybrid-system right-hand side.
target_include_directories(brachio_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)

# The integration methods side by side on one rollout (a table, not Google Benchmark).
add_executable(brachio_bench_methods bench_methods.cc)
target_link_libraries(brachio_bench_methods PRIVATE brachio::core)
target_compile_options(brachio_bench_methods PRIVATE ${BRACHIO_WARNINGS})
target_compile_definitions(brachio_bench_methods PRIVATE ${BRACHIO_DEFINITIONS})
