add_executable(qlasim
  qlasim.cpp
  cmd_info.cpp
  cmd_qasm.cpp
  cmd_compile.cpp
  cmd_qla.cpp
  cmd_noise.cpp)
target_link_libraries(qlasim PRIVATE qlasim::circuit qlasim::simulator qlasim::noise CLI11::CLI11 nlohmann_json::nlohmann_json)
if(TARGET qlasim::qla)
  target_link_libraries(qlasim PRIVATE qlasim::qla)
endif()
if(QLASIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
