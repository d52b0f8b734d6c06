qlasim_add_test(test_circuit test_circuit.cpp)
qlasim_add_test(test_gates test_gates.cpp)
qlasim_add_test(test_unitary test_unitary.cpp)
qlasim_add_test(test_families test_families.cpp)
