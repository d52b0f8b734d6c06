#pragma once
// OpenQASM in and out.
//
//  - to_qasm2: OpenQASM 2.0 that a consumer knowing only qelib1.inc can run. The global phase is
//    dropped (2.0 cannot say it); gates qelib1.inc lacks are written in place as qelib1 gates.
//  - to_qasm3: OpenQASM 3.0 with stdgates.inc, ctrl @ / negctrl @ / ctrl(k) @ modifiers and gphase.
//  - parse / parse_file: OpenQASM 2.0 (the whole language) when the header says 2.0, otherwise
//    OpenQASM 3 (program.hpp; the header is optional), lowered to a Circuit. A 3.0 program with
//    run-time classical control is refused here: qasm::load (program.hpp) reads it as a Program.
//
// Errors: parse throws ParseErrors (a ParseError whose what() lists every collected error, one per
// line, each "file:line:col: message"); the first error's position is the ParseError's position.
// Bounds (file size, nesting, operation count, ...) are in Limits; see docs/openqasm.md.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "circuit/circuit.hpp"
#include "circuit/error.hpp"

namespace qlasim::qasm {

struct Limits {
  // Bytes per file (main file and each include; an include is bounded like the program including
  // it), by the program's version: the 3.0 reader holds about 250 bytes of syntax tree per input
  // byte, the 2.0 reader far less (docs/openqasm.md, Limits). A file without a header is read as
  // 3.0. `qlasim run/convert --max-file-mib` sets both.
  std::size_t max_file_bytes_qasm2 = std::size_t{64} << 20;
  std::size_t max_file_bytes_qasm3 = std::size_t{16} << 20;
  int max_include_depth = 16;                           // nested include files
  int max_expression_depth = 500;                       // nesting of parentheses / unary operators
  int max_gate_call_depth = 100;                        // gate definitions calling gate definitions
  std::size_t max_operations = 2'000'000;               // operations in the resulting circuit
  std::size_t max_errors = 20;                          // errors collected before stopping
  std::uint64_t max_loop_iterations = 10'000'000;       // 3.0: loop iterations in one run (all loops)
  int max_call_depth = 100;                             // 3.0: subroutine calls nested (recursion)
  std::uint64_t max_subroutine_calls = 1'000'000;      // 3.0: subroutine calls in one run (all, nested or not)
};

// Every error of one parse; what() is the errors' messages joined by newlines.
class ParseErrors : public ParseError {
 public:
  explicit ParseErrors(std::vector<ParseError> errors);
  const std::vector<ParseError>& errors() const noexcept { return errors_; }

 private:
  std::vector<ParseError> errors_;
};

std::string to_qasm2(const Circuit& circuit);
std::string to_qasm3(const Circuit& circuit);

// `filename` names the text in messages; include files other than qelib1.inc / stdgates.inc are
// resolved relative to its directory.
Circuit parse(std::string_view text, const std::string& filename = "<input>", const Limits& limits = {});
// Reads the file (read_program) and parses it.
Circuit parse_file(const std::string& path, const Limits& limits = {});

// Text of a file or of standard input ("-"), refusing more than max_bytes (ResourceLimit) and
// reporting a file that cannot be opened or read as IoError (with its errno).
std::string read_source(const std::string& path, std::size_t max_bytes);
// Text of an OpenQASM program file or of standard input ("-"): read_source, the size bounded by
// the limit of the version its header declares (Limits::max_file_bytes_qasm2 / _qasm3; a larger
// file is read only up to the larger of the two). Used by parse_file, load_file and the CLI.
std::string read_program(const std::string& path, const Limits& limits = {});

// Shortest text that reads back as exactly `value`: a pi fraction ("pi/4", "-3*pi/2") when the
// value is one, else the shortest round-trip decimal.
std::string format_angle(double value);
// A phase for reading (the dropped-phase comment of to_qasm2): modulo 2 pi into (-pi, pi], as a
// pi fraction reduced in whole numbers when the value is one exactly (689*pi/13 = 53 pi is "pi"),
// else the shortest decimal of the reduced value; "0" for whole turns.
std::string format_phase(double value);

}  // namespace qlasim::qasm
