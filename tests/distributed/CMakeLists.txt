# The distributed state vector under mpirun with 1, 2 and 4 ranks (oversubscribed on small
# machines; root allowed since CI runs as root). One GoogleTest binary, its own MPI main.
add_executable(test_distributed test_distributed.cpp test_noisy.cpp test_main.cpp)
target_link_libraries(test_distributed PRIVATE qlasim::options qlasim::distributed qlasim_test_reference GTest::gtest)
set(QLASIM_MPI_TEST_ENV OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
    OMPI_MCA_rmaps_base_oversubscribe=1)
foreach(np 1 2 4)
  add_test(NAME distributed_np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} --oversubscribe ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:test_distributed> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(distributed_np${np} PROPERTIES TIMEOUT 120 ENVIRONMENT "${QLASIM_MPI_TEST_ENV}"
                       LABELS distributed)
endforeach()
# The command line under mpirun: run (JSON equal to one process), refusals, a killed rank, learn.
add_test(NAME distributed_cli
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:qlasim> ${MPIEXEC_EXECUTABLE}
                 ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
set_tests_properties(distributed_cli PROPERTIES TIMEOUT 180 LABELS distributed)
