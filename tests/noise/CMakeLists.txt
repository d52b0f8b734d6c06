# The noise room: channels vs their formulas, the density matrix vs U rho U^dagger, the model
# reader's messages, trajectories vs the density matrix, and `qlasim run --noise`.
qlasim_add_test(test_noise test_channels.cpp test_model.cpp test_trajectories.cpp LIBS qlasim::noise nlohmann_json::nlohmann_json)
add_dependencies(test_noise qlasim)
target_compile_definitions(test_noise PRIVATE QLASIM_EXE="$<TARGET_FILE:qlasim>" QLASIM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
