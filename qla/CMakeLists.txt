add_library(qlasim_qla
  compiler.cpp)
add_library(qlasim::qla ALIAS qlasim_qla)
target_link_libraries(qlasim_qla PUBLIC qlasim::circuit qlasim::simulator qlasim::noise qlasim::options)

# The learner (issue 4): gridworlds with the built-in maps of qla/maps, registers, agents, experiments.
include(maps/embed.cmake)
qlasim_embed_maps(QLASIM_BUILTIN_MAPS paper13 paper20 open13)
target_sources(qlasim_qla PRIVATE gridworld.cpp register.cpp noisy_registers.cpp agents.cpp experiment.cpp checkpoint.cpp ${QLASIM_BUILTIN_MAPS})
target_link_libraries(qlasim_qla PRIVATE nlohmann_json::nlohmann_json)
