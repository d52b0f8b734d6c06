qlasim_add_test(test_circuit test_circuit.cpp)
