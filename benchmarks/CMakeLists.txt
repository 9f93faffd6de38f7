find_package(benchmark REQUIRED)

# Google Benchmark suite of the operators and the fused loss. LOL_SIMD=scalar|sse2|avx2|avx512
# selects the target for a run.
add_executable(lol_bench bench_operators.cpp bench_estimators.cpp)
target_link_libraries(lol_bench PRIVATE lol::lol benchmark::benchmark_main)
lol_own_code(lol_bench)

# The goals that compare lol with itself, the machine or OpenCV (threads, the streaming bound, the
# dilation's flatness in r, cv::dilate), timed in interleaved pairs.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_executable(lol_bench_pairs bench_pairs.cpp)
target_link_libraries(lol_bench_pairs PRIVATE lol::lol CLI11::CLI11 nlohmann_json::nlohmann_json)
lol_own_code(lol_bench_pairs)

# lol against OpenCV 4.6 (dilation, the light-cone radius) and the streaming bound, when OpenCV is
# installed (scripts/setup.sh installs it).
find_package(OpenCV QUIET COMPONENTS core imgproc)
if(OpenCV_FOUND)
  add_executable(lol_bench_opencv bench_opencv.cpp)
  target_include_directories(lol_bench_opencv SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(lol_bench_opencv PRIVATE lol::lol benchmark::benchmark_main ${OpenCV_LIBS})
  lol_own_code(lol_bench_opencv)
  # The pairs time lol's dilation against cv::dilate too.
  target_include_directories(lol_bench_pairs SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(lol_bench_pairs PRIVATE ${OpenCV_LIBS})
  target_compile_definitions(lol_bench_pairs PRIVATE LOL_BENCH_OPENCV=1)
endif()
