# The Python module `qlasim` (docs/python.md): one extension, qlasim._core, over the libraries, and
# the pure-Python package files around it. The build tree's python/ folder is importable
# (PYTHONPATH=BUILD/python); `pip install ./python --no-build-isolation` builds the same through
# python/setup.py.
#
# Debian's interpreter is the one with Debian's numpy/pytest: /usr/bin/python3 unless
# Python3_EXECUTABLE says otherwise.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the qlasim module")
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python3_FOUND)
  message(FATAL_ERROR "qlasim: Python 3 development files not found. Install the Debian package 'python3-dev' "
                      "(tools/install-deps), or configure with -DQLASIM_BUILD_PYTHON=OFF.")
endif()
qlasim_require(pybind11 pybind11-dev CONFIG)

set(QLASIM_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "Importable qlasim package in the build tree")
# NO_EXTRAS: no LTO (its serial link took minutes here and gains nothing for conversion code).
pybind11_add_module(qlasim_python MODULE NO_EXTRAS src/module.cpp src/circuit.cpp src/simulator.cpp src/qla.cpp)
target_link_libraries(qlasim_python PRIVATE qlasim::options qlasim::circuit qlasim::simulator qlasim::qla)
set_target_properties(qlasim_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${QLASIM_PYTHON_DIR}/qlasim)

# The package's Python files, copied next to the extension on every build.
set(package_files __init__.py __init__.pyi qla.py qla.pyi _core.pyi py.typed)
foreach(f ${package_files})
  add_custom_command(OUTPUT ${QLASIM_PYTHON_DIR}/qlasim/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/qlasim/${f}
                             ${QLASIM_PYTHON_DIR}/qlasim/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/qlasim/${f})
  list(APPEND package_outputs ${QLASIM_PYTHON_DIR}/qlasim/${f})
endforeach()
add_custom_target(qlasim_python_files ALL DEPENDS ${package_outputs})
add_dependencies(qlasim_python qlasim_python_files)
