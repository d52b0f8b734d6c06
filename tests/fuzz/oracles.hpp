#pragma once
// What "correct" means for one fuzz input, shared by the libFuzzer targets (fuzz_*.cpp) and the
// GoogleTest that replays the corpus and every saved regression (test_regressions.cpp).
//
// Each check returns an empty optional when the reader behaved: it rejected the input with a
// qlasim::Error (the contract for bad input), or it accepted it and the result is consistent.
// It returns a description of the problem otherwise. Any exception that is not a qlasim::Error
// propagates to the caller, which treats it as a finding too.
#include <cstdint>
#include <optional>
#include <utility>
#include <string>
#include <string_view>
#include <vector>

#include "circuit/error.hpp"

#ifdef QLASIM_FUZZ_QASM
#include "circuit/qasm/program.hpp"
#include "circuit/qasm/qasm.hpp"
#endif
#ifdef QLASIM_FUZZ_GRIDWORLD
#include "qla/gridworld.hpp"
#endif

namespace qlasim::fuzz {

using Problem = std::optional<std::string>;

// The text with every line end ("\r\n", lone "\r", "\n") written as `eol`.
inline std::string with_line_ends(std::string_view text, std::string_view eol) {
  std::string out;
  out.reserve(text.size() + text.size() / 8);
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\r' || text[i] == '\n') {
      if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      out += eol;
    } else {
      out += text[i];
    }
  }
  return out;
}

// Differential check of line ends: `read` (text -> a comparable result, or the error message)
// must give the same answer for the text (without a leading byte-order mark) with "\n", with
// "\r\n" and with "\r" line ends, and with a UTF-8 byte-order mark in front.
template <typename Read>
Problem check_line_ends(std::string_view text, const Read& read) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (text.substr(0, kBom.size()) == kBom) text.remove_prefix(kBom.size());
  const std::string lf = with_line_ends(text, "\n");
  const auto want = read(lf);
  const std::pair<const char*, std::string> variants[] = {
      {"\\r\\n line ends", with_line_ends(text, "\r\n")},
      {"\\r line ends", with_line_ends(text, "\r")},
      {"a byte-order mark", std::string(kBom) + lf}};
  const bool second_mark = lf.substr(0, kBom.size()) == kBom;  // a mark after the first one is text
  for (const auto& [what, variant] : variants) {
    if (second_mark && what == variants[2].first) continue;
    if (read(variant) != want) return std::string("the text with ") + what + " reads differently from the text with \\n";
  }
  return std::nullopt;
}

#ifdef QLASIM_FUZZ_QASM
// The OpenQASM importer. A circuit that parses is written back with to_qasm3 (which may refuse a
// circuit it cannot express, with a qlasim::Error), and that text must parse again with the same
// qubit and classical bit counts: the importer reads every text the exporter writes (qasm.hpp).
//
// A 3.0 program with run-time classical control is run for a few shots against a machine that
// keeps no state (measurements alternate 0, 1): every gate it is given must be on a qubit that
// exists and pass Circuit's validation.
class CheckingMachine final : public qasm::Machine {
 public:
  void add_qubits(int count) override { qubits_ += count; }
  void apply(const Gate& gate) override {
    Circuit c(qubits_);
    c.append(gate);  // throws InvalidArgument (a finding below) for a bad qubit or gate
  }
  bool measure(Qubit q) override {
    check(q);
    return (flip_ ^= true);
  }
  void reset(Qubit q) override { check(q); }
  void global_phase(double) override {}
  std::string problem;

 private:
  void check(Qubit q) {
    if (q < 0 || q >= qubits_) problem = "measure/reset of qubit " + std::to_string(q) + " of " + std::to_string(qubits_);
  }
  int qubits_ = 0;
  bool flip_ = false;
};

inline Problem check_qasm_program(const qasm::Program& program) {
  for (int shot = 0; shot < 2; ++shot) {
    CheckingMachine m;
    std::vector<std::uint8_t> bits;
    try {
      program.run_shot(m, bits);
    } catch (const InvalidArgument& e) {
      return std::string("a run-time program produced an invalid gate: ") + e.what();
    } catch (const Error&) {
      return std::nullopt;  // e.g. a loop over its limit
    }
    if (!m.problem.empty()) return m.problem;
  }
  return std::nullopt;
}

inline Problem check_qasm_once(std::string_view text, const std::string& name, const qasm::Limits& limits) {
  Circuit circuit;
  try {
    const qasm::Program program = qasm::load(text, name, limits);
    if (!program.is_static()) return check_qasm_program(program);
    circuit = program.circuit();
  } catch (const Error&) {
    return std::nullopt;
  }
  std::string written;
  try {
    written = qasm::to_qasm3(circuit);
  } catch (const Error&) {
    return std::nullopt;
  }
  try {
    const Circuit back = qasm::parse(written, name + ":to_qasm3", limits);
    if (back.num_qubits() != circuit.num_qubits() || back.num_clbits() != circuit.num_clbits())
      return "to_qasm3 output reads back with other register sizes:\n" + written;
  } catch (const Error& e) {
    return std::string("to_qasm3 output does not parse again: ") + e.what() + "\n--- to_qasm3 output ---\n" + written;
  }
  return std::nullopt;
}

inline Problem check_qasm(std::string_view text, const std::string& name, const qasm::Limits& limits = {}) {
  if (Problem p = check_qasm_once(text, name, limits)) return p;
  // The same circuit, or the same messages (positions included), whatever the line ends.
  return check_line_ends(text, [&](const std::string& t) -> std::pair<std::optional<Circuit>, std::string> {
    try {
      return {qasm::parse(t, name, limits), ""};
    } catch (const Error& e) {
      return {std::nullopt, e.what()};
    }
  });
}
#endif

#ifdef QLASIM_FUZZ_GRIDWORLD
// The map reader, with 4 and with 8 actions. A map that parses must be consistent (start and goal
// free cells inside the grid, every step stays inside the grid and out of walls, the goal
// reachable), and to_text() must read back as the same map.
inline Problem check_gridworld_map(const qla::Gridworld& g) {
  const int n = g.num_states();
  if (g.rows() < 1 || g.cols() < 1 || g.rows() > qla::Gridworld::kMaxSide || g.cols() > qla::Gridworld::kMaxSide)
    return "grid size " + std::to_string(g.rows()) + "x" + std::to_string(g.cols()) + " out of range";
  if (g.start() < 0 || g.start() >= n || g.goal() < 0 || g.goal() >= n) return "start or goal outside the grid";
  if (g.is_wall(g.start()) || g.is_wall(g.goal())) return "start or goal is a wall";
  if (g.shortest_path() < 0) return "accepted a map whose goal is unreachable";
  for (int s = 0; s < n; ++s) {
    if (g.is_wall(s)) continue;
    for (int a = 0; a < g.num_actions(); ++a) {
      const int t = g.step(s, a).next;
      if (t < 0 || t >= n || g.is_wall(t))
        return "step from state " + std::to_string(s) + " with action " + std::to_string(a) + " goes to " +
               std::to_string(t);
    }
  }
  return std::nullopt;
}

inline Problem check_gridworld(std::string_view text, const std::string& name) {
  for (const int actions : {4, 8}) {
    Problem ends = check_line_ends(text, [&](const std::string& t) -> std::string {
      try {
        return qla::Gridworld::parse(t, name, actions).to_text();
      } catch (const Error& e) {
        return std::string("error: ") + e.what();
      }
    });
    if (ends) return ends;
    std::optional<qla::Gridworld> g;
    try {
      g = qla::Gridworld::parse(text, name, actions);
    } catch (const Error&) {
      continue;
    }
    if (Problem p = check_gridworld_map(*g)) return p;
    try {
      const auto again = qla::Gridworld::parse(g->to_text(), name + ":to_text", actions);
      if (again.to_text() != g->to_text() || again.start() != g->start() || again.goal() != g->goal() ||
          again.shortest_path() != g->shortest_path())
        return "to_text() does not read back as the same map";
    } catch (const Error& e) {
      return std::string("to_text() of an accepted map is rejected: ") + e.what();
    }
  }
  return std::nullopt;
}
#endif

}  // namespace qlasim::fuzz
