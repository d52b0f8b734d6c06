# Google Benchmark binaries (QLASIM_BUILD_BENCH). tools/bench/run builds and runs them.
add_executable(bench_simulator bench_simulator.cpp)
target_link_libraries(bench_simulator PRIVATE qlasim::options qlasim::simulator qlasim::qla benchmark::benchmark
                      OpenMP::OpenMP_CXX)
# The C++ half of tools/bench/python-overhead (per-call cost of simulate() from Python).
add_executable(bench_run_call bench_run_call.cpp)
target_link_libraries(bench_run_call PRIVATE qlasim::options qlasim::simulator benchmark::benchmark)
# The noise targets (issue 13): tools/bench/noise runs it.
add_executable(bench_noise bench_noise.cpp)
target_link_libraries(bench_noise PRIVATE qlasim::options qlasim::noise qlasim::qla benchmark::benchmark)
# The OpenMP threshold (issue 11): tools/bench/threshold runs it.
add_executable(bench_threads bench_threads.cpp)
target_link_libraries(bench_threads PRIVATE qlasim::options qlasim::simulator benchmark::benchmark OpenMP::OpenMP_CXX)
# The distributed state vector under mpirun (docs/distributed.md): tools/bench/distributed runs it.
if(QLASIM_MPI)
  add_executable(bench_distributed bench_distributed.cpp)
  target_link_libraries(bench_distributed PRIVATE qlasim::options qlasim::distributed benchmark::benchmark)
endif()
