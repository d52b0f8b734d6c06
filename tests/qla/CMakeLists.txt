qlasim_add_test(test_compiler test_compiler.cpp LIBS qlasim::qla)
qlasim_add_test(test_gridworld test_gridworld.cpp LIBS qlasim::qla)
qlasim_add_test(test_learner test_register.cpp test_experiment.cpp test_readings.cpp LIBS qlasim::qla nlohmann_json::nlohmann_json)
qlasim_add_test(test_checkpoint test_checkpoint.cpp LIBS qlasim::qla)
# Process level: qlasim learn stopped by SIGINT/SIGTERM/SIGKILL and resumed equals the run left alone.
add_test(NAME qla_checkpoint_cli
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_cli.sh $<TARGET_FILE:qlasim> ${CMAKE_CURRENT_BINARY_DIR}/checkpoint_cli_work)
set_tests_properties(qla_checkpoint_cli PROPERTIES TIMEOUT 120)
qlasim_add_test(test_noisy_registers test_noisy_registers.cpp LIBS qlasim::qla)
