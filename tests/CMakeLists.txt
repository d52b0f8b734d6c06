include(GoogleTest)

# The slow, obviously-correct dense reference (Kronecker products) every kernel is checked against.
add_library(qlasim_test_reference INTERFACE)
target_include_directories(qlasim_test_reference INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qlasim_test_reference INTERFACE qlasim::circuit qlasim::simulator GTest::gtest)

# qlasim_add_test(name sources... LIBS libs...): one GoogleTest binary, registered with ctest.
function(qlasim_add_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE qlasim::options qlasim_test_reference GTest::gtest_main ${T_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

add_subdirectory(circuit)
add_subdirectory(simulator)
add_subdirectory(qla)
add_subdirectory(passes)
add_subdirectory(fuzz)
add_subdirectory(qasm)
add_subdirectory(noise)
if(QLASIM_MPI)
  add_subdirectory(distributed)
endif()
# Not under sanitizers: the installed package does not pass -fsanitize on (it is for qlasim's own
# build only), so a consumer could not link the instrumented libraries.
if(NOT QLASIM_SANITIZE)
  add_subdirectory(cmake)
endif()
if(QLASIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
