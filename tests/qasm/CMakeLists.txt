qlasim_add_test(test_qasm test_qasm_parse.cpp test_qasm_errors.cpp test_qasm_roundtrip.cpp test_qasm3.cpp test_qasm_hostile.cpp)

# The command line, run as a program: `qlasim run` output shapes and `qlasim convert`.
qlasim_add_test(test_qasm_cli test_qasm_cli.cpp test_cli_output.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_qasm_cli qlasim)
target_compile_definitions(test_qasm_cli PRIVATE
  QLASIM_EXE="$<TARGET_FILE:qlasim>"
  QLASIM_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
  QLASIM_EXAMPLES="${PROJECT_SOURCE_DIR}/examples/qasm")
