find_package(benchmark REQUIRED)

# Google Benchmark suite of the operators and the fused loss. LOL_SIMD=scalar|sse2|avx2|avx512
# selects the target for a run.
add_executable(lol_bench bench_operators.cpp bench_estimators.cpp)
target_link_libraries(lol_bench PRIVATE lol::lol benchmark::benchmark_main)
lol_own_code(lol_bench)
