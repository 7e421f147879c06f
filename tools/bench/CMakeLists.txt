find_package(benchmark REQUIRED)

# Design-side figures: `crest design` in-process for Table I (target under 20 ms).
add_executable(bench_design bench_design.cpp)
target_compile_definitions(bench_design PRIVATE CREST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_design PRIVATE crest::io benchmark::benchmark benchmark::benchmark_main)
crest_set_warnings(bench_design)

# The stability certificate for Table I (target: solve under 100 ms).
add_executable(bench_stability bench_stability.cpp)
target_compile_definitions(bench_stability PRIVATE CREST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_stability PRIVATE crest::io benchmark::benchmark benchmark::benchmark_main)
crest_set_warnings(bench_stability)

# The closed loop in one process and its cores (target: crest simulate at 1000x real time at 20 kHz).
add_executable(bench_loop bench_loop.cpp)
target_compile_definitions(bench_loop PRIVATE CREST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_loop PRIVATE crest::components crest::studies benchmark::benchmark benchmark::benchmark_main)
crest_set_warnings(bench_loop)
crest_loop_executable(bench_loop)

