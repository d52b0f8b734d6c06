# Google Benchmark binaries (QLASIM_BUILD_BENCH). tools/bench/run builds and runs them.
add_executable(bench_simulator bench_simulator.cpp)
target_link_libraries(bench_simulator PRIVATE qlasim::options qlasim::simulator qlasim::qla benchmark::benchmark
                      OpenMP::OpenMP_CXX)
# The noise targets (issue 13): tools/bench/noise runs it.
add_executable(bench_noise bench_noise.cpp)
target_link_libraries(bench_noise PRIVATE qlasim::options qlasim::noise qlasim::qla benchmark::benchmark)
