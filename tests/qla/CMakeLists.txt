qlasim_add_test(test_compiler test_compiler.cpp LIBS qlasim::qla)
