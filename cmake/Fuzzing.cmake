# libFuzzer support (QLASIM_BUILD_FUZZ=ON): clang only. Every qlasim target is compiled with
# coverage instrumentation (-fsanitize=fuzzer-no-link, via qlasim::options); the fuzz targets of
# tests/fuzz link libFuzzer's main with qlasim_add_fuzzer. Combine with QLASIM_SANITIZE (tools/fuzz
# uses address,undefined) so that memory errors and undefined behaviour stop the fuzzer.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR
    "qlasim: QLASIM_BUILD_FUZZ needs clang (libFuzzer), found ${CMAKE_CXX_COMPILER_ID}. Configure with "
    "-DCMAKE_CXX_COMPILER=clang++-14 (Debian packages clang-14 libclang-rt-14-dev libomp-14-dev; "
    "tools/install-deps --with-fuzz installs them), or use tools/fuzz.")
endif()
target_compile_options(qlasim_options INTERFACE -fsanitize=fuzzer-no-link)

# qlasim_add_fuzzer(name source LIBS libs...): one libFuzzer binary.
function(qlasim_add_fuzzer name source)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE qlasim::options ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
