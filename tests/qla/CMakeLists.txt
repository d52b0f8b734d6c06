qlasim_add_test(test_compiler test_compiler.cpp LIBS qlasim::qla)
qlasim_add_test(test_gridworld test_gridworld.cpp LIBS qlasim::qla)
qlasim_add_test(test_learner test_register.cpp test_experiment.cpp LIBS qlasim::qla nlohmann_json::nlohmann_json)
qlasim_add_test(test_checkpoint test_checkpoint.cpp LIBS qlasim::qla)
