# The Python module's pytest suite (one ctest entry per file so ctest -j runs them side by side), the
# examples/python scripts, run as a user runs them. Debian's interpreter (Python3_EXECUTABLE).
set(py_env "PYTHONPATH=${QLASIM_PYTHON_DIR}" "QLASIM_EXE=$<TARGET_FILE:qlasim>" "PYTHONDONTWRITEBYTECODE=1"
           "MPLBACKEND=Agg")
foreach(name circuit simulate errors qla runtime types docs paths)
  add_test(NAME python_${name}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(python_${name} PROPERTIES ENVIRONMENT "${py_env}" TIMEOUT 300)
endforeach()

set(examples ${PROJECT_SOURCE_DIR}/examples/python)
add_test(NAME python_example_circuit COMMAND ${Python3_EXECUTABLE} ${examples}/circuit.py)
add_test(NAME python_example_learning_curve
         COMMAND ${Python3_EXECUTABLE} ${examples}/learning_curve.py --episodes 300 --seeds 3
                 --out ${CMAKE_CURRENT_BINARY_DIR}/learning_curve.png)
set_tests_properties(python_example_circuit python_example_learning_curve PROPERTIES ENVIRONMENT "${py_env}" TIMEOUT 300)
