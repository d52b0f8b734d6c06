qlasim_add_test(test_decompose test_decompose.cpp)
qlasim_add_test(test_swaps test_swaps.cpp)
