add_library(qlasim_qla
  compiler.cpp)
add_library(qlasim::qla ALIAS qlasim_qla)
target_link_libraries(qlasim_qla PUBLIC qlasim::circuit qlasim::simulator qlasim::options)
