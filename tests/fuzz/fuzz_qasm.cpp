// libFuzzer target: the OpenQASM importer, qlasim::qasm::parse (checks in oracles.hpp).
// A qlasim::Error is the expected answer to bad input; a finding (inconsistent result, another
// exception escaping, a crash, a sanitizer report, a leak, a timeout) stops the fuzzer.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#define QLASIM_FUZZ_QASM
#include "tests/fuzz/oracles.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (const auto problem = qlasim::fuzz::check_qasm(text, "<fuzz>")) {
    std::fprintf(stderr, "fuzz_qasm: %s\n", problem->c_str());
    std::abort();
  }
  return 0;
}
