# Speed benchmarks (Catch2 v2), built on request: -DSHAKEARRAY_BUILD_BENCH=ON.
find_package(Catch2 2 REQUIRED)
add_executable(shakearray_bench bench_simulator.cpp bench_fft.cpp bench_identify.cpp bench_compensators.cpp bench_tune.cpp bench_suite.cpp)
target_link_libraries(shakearray_bench PRIVATE shakearray_core shakearray_compensators shakearray_identify shakearray_experiments Catch2::Catch2 shakearray_warnings)
target_compile_definitions(shakearray_bench PRIVATE SHAKEARRAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
