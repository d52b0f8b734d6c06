# Fuzzing (docs/hardening.md). Two parts:
#  - test_fuzz_regressions (normal GoogleTest build): every file of corpus/ and regressions/ goes
#    through the readers, which must accept it or throw qlasim::Error;
#  - with QLASIM_BUILD_FUZZ (clang, tools/fuzz): the libFuzzer binaries fuzz_qasm, fuzz_gridworld.
# The readers are built by other parts of the tree; a target is only defined once its reader exists.
set(QLASIM_HAVE_QASM_READER OFF)
set(QLASIM_HAVE_MAP_READER OFF)
if(EXISTS ${PROJECT_SOURCE_DIR}/circuit/qasm/qasm.hpp)
  set(QLASIM_HAVE_QASM_READER ON)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/qla/gridworld.hpp)
  set(QLASIM_HAVE_MAP_READER ON)
endif()

if(QLASIM_BUILD_TESTS)
  qlasim_add_test(test_fuzz_regressions test_regressions.cpp LIBS qlasim::qla)
  target_compile_definitions(test_fuzz_regressions PRIVATE
    QLASIM_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    $<$<BOOL:${QLASIM_HAVE_QASM_READER}>:QLASIM_FUZZ_QASM>
    $<$<BOOL:${QLASIM_HAVE_MAP_READER}>:QLASIM_FUZZ_GRIDWORLD>)
endif()

if(QLASIM_BUILD_FUZZ)
  if(QLASIM_HAVE_QASM_READER)
    qlasim_add_fuzzer(fuzz_qasm fuzz_qasm.cpp LIBS qlasim::circuit)
  endif()
  if(QLASIM_HAVE_MAP_READER)
    qlasim_add_fuzzer(fuzz_gridworld fuzz_gridworld.cpp LIBS qlasim::qla)
  endif()
endif()
