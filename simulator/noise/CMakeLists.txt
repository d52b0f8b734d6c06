# The noise room (issue 13): channels, noise models (JSON), trajectories and the density matrix.
# Its own target so that simulator/ stays free of the JSON reader; arrows point down only
# (noise -> simulator -> circuit).
add_library(qlasim_noise
  channel.cpp
  model.cpp
  model_json.cpp
  density_matrix.cpp
  trajectory.cpp)
add_library(qlasim::noise ALIAS qlasim_noise)
target_link_libraries(qlasim_noise PUBLIC qlasim::simulator qlasim::circuit qlasim::options
                      PRIVATE nlohmann_json::nlohmann_json)
