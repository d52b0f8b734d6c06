// The OpenQASM 2.0 reader: gates. Library and user gate definitions (with their bodies), the checks
// of a call's shape, and gate calls: expansion through the definitions into qlasim gates, counted
// against the operation limit and emitted into the circuit.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "circuit/qasm/parser2_internal.hpp"

namespace qlasim::qasm::detail::qasm2 {
namespace {

constexpr std::uint64_t kHuge = std::uint64_t{1} << 62;
std::uint64_t saturating_add(std::uint64_t a, std::uint64_t b) { return a >= kHuge - std::min(b, kHuge) ? kHuge : a + b; }
std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
  if (a == 0 || b == 0) return 0;
  return a > kHuge / b ? kHuge : a * b;
}

}  // namespace

void Parser::define_library_gate(const LibraryGate& g) {
  auto def = std::make_unique<GateDef>();
  def->name = std::string(g.name);
  def->num_params = g.num_params;
  def->num_qubits = g.num_qubits;
  def->native = &g;
  Sequence probe;
  std::vector<Qubit> qs(static_cast<std::size_t>(g.num_qubits));
  for (int i = 0; i < g.num_qubits; ++i) qs[static_cast<std::size_t>(i)] = i;
  g.build(std::vector<double>(static_cast<std::size_t>(g.num_params), 0.0), qs, probe);
  def->size = probe.gates.size();
  gates_[def->name] = def.get();
  gate_store_.push_back(std::move(def));
}

void Parser::gate_definition(bool opaque) {
  next();  // gate or opaque
  const Token name = expect_identifier("a gate name");
  auto def = std::make_unique<GateDef>();
  def->name = name.text;
  def->opaque = opaque;
  def->user = true;
  std::vector<std::string> params, qubits;
  if (is_symbol("(")) {
    next();
    if (!is_symbol(")")) {
      do {
        const Token p = expect_identifier("a parameter name");
        if (std::find(params.begin(), params.end(), p.text) != params.end())
          fail(p, "parameter '" + p.text + "' is declared twice in gate '" + name.text + "'");
        params.push_back(p.text);
      } while (accept(","));
    }
    expect(")");
  }
  do {
    const Token q = expect_identifier("a qubit argument name");
    if (std::find(qubits.begin(), qubits.end(), q.text) != qubits.end())
      fail(q, "qubit argument '" + q.text + "' is declared twice in gate '" + name.text + "'");
    qubits.push_back(q.text);
  } while (accept(","));
  def->num_params = static_cast<int>(params.size());
  def->num_qubits = static_cast<int>(qubits.size());
  if (opaque) {
    expect(";");
  } else {
    expect("{");
    ++open_braces_;
    ++gate_depth_;
    params_ = &params;
    while (!is_symbol("}")) {
      if (at_end()) fail(peek(), "expected '}' to close gate '" + name.text + "', found end of file");
      def->body.push_back(body_statement(qubits, name.text));
    }
    params_ = nullptr;
    --gate_depth_;
    --open_braces_;
    next();
  }
  const auto it = gates_.find(name.text);
  if (it != gates_.end() && it->second->user)
    fail(name, "gate '" + name.text + "' is already defined");
  if (qregs_.count(name.text) || cregs_.count(name.text))
    fail(name, "'" + name.text + "' is already declared as a register");
  def->file = file_;
  for (const auto& op : def->body)
    def->size = saturating_add(def->size, op.kind == BodyOp::Barrier ? 1 : op.gate->size);
  gates_[name.text] = def.get();
  gate_store_.push_back(std::move(def));
}

BodyOp Parser::body_statement(const std::vector<std::string>& qubits, const std::string& gate_name) {
  BodyOp op;
  op.where = peek();
  if (peek().kind == Tok::Bad) fail(peek(), peek().text);
  if (peek().kind != Tok::Identifier) fail(peek(), "expected a gate call in the body of '" + gate_name + "', found " + describe(peek()));
  const std::string w = peek().text;
  auto arg_list = [&](bool allow_empty) {
    std::vector<int> args;
    if (allow_empty && is_symbol(";")) return args;
    do {
      const Token q = expect_identifier("a qubit argument");
      if (is_symbol("[")) fail(peek(), "gate bodies use their qubit arguments whole; indexing is not allowed here");
      const auto f = std::find(qubits.begin(), qubits.end(), q.text);
      if (f == qubits.end()) fail(q, "'" + q.text + "' is not a qubit argument of gate '" + gate_name + "'");
      args.push_back(static_cast<int>(f - qubits.begin()));
    } while (accept(","));
    return args;
  };
  if (w == "barrier") {
    next();
    op.kind = BodyOp::Barrier;
    op.args = arg_list(false);
    expect(";");
    return op;
  }
  if (w == "measure" || w == "reset" || w == "if" || w == "gate" || w == "qreg" || w == "creg" || w == "opaque")
    fail(peek(), "'" + w + "' is not allowed inside a gate definition");
  const Token name = expect_identifier("a gate name");
  op.where = name;
  if (name.text == gate_name)
    fail(name, "gate '" + gate_name + "' calls itself; recursive gate definitions are not allowed");
  op.gate = lookup_gate(name);
  if (is_symbol("(")) {
    next();
    if (!is_symbol(")")) {
      do op.params.push_back(expression());
      while (accept(","));
    }
    expect(")");
  }
  op.args = arg_list(false);
  expect(";");
  check_call_shape(name, *op.gate, op.params.size(), op.args.size());
  for (std::size_t i = 0; i < op.args.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (op.args[i] == op.args[j])
        fail(name, "qubit argument '" + qubits[static_cast<std::size_t>(op.args[i])] + "' is used twice in one call of '" +
                       name.text + "'");
  return op;
}

const GateDef* Parser::lookup_gate(const Token& name) {
  const auto it = gates_.find(name.text);
  if (it != gates_.end()) return it->second;
  if (failed_names_.count(name.text)) throw Suppressed{};
  std::string hint;
  if (!library_loaded_) hint = " (did you forget 'include \"qelib1.inc\";'?)";
  if (gate_depth_ > 0) hint += "; a gate body can only call gates defined before it";
  fail(name, "undefined gate '" + name.text + "'" + hint);
}

void Parser::check_call_shape(const Token& name, const GateDef& g, std::size_t nparams, std::size_t nargs) {
  if (nparams != static_cast<std::size_t>(g.num_params))
    fail(name, "gate '" + g.name + "' takes " + std::to_string(g.num_params) + " parameter" +
                   (g.num_params == 1 ? "" : "s") + ", found " + std::to_string(nparams));
  const std::size_t want = static_cast<std::size_t>(g.num_qubits);
  if (nargs != want)
    fail(name, "gate '" + g.name + "' takes " + std::to_string(want) + " qubit argument" + (want == 1 ? "" : "s") +
                   ", found " + std::to_string(nargs));
}

void Parser::gate_call() {
  const Token name = expect_identifier("a gate name");
  const GateDef* g = lookup_gate(name);
  std::vector<ExprPtr> params;
  if (accept("(")) {
    if (!is_symbol(")")) {
      do params.push_back(expression());
      while (accept(","));
    }
    expect(")");
  }
  std::vector<Operand> args;
  if (!is_symbol(";")) {
    do args.push_back(operand(true));
    while (accept(","));
  }
  expect(";");
  check_call_shape(name, *g, params.size(), args.size());
  std::vector<double> values;
  for (const auto& p : params) values.push_back(value_of(*p, {}, name));
  const int width = broadcast(args);
  const std::uint64_t total = saturating_add(ops_.size(), saturating_mul(static_cast<std::uint64_t>(width), g->size));
  if (total > limits_.max_operations)
    throw ResourceLimit(file_ + ":" + std::to_string(name.line) + ":" + std::to_string(name.column) +
                        ": the circuit exceeds the limit of " + std::to_string(limits_.max_operations) + " operations");
  for (int k = 0; k < width; ++k) {
    std::vector<Qubit> qs;
    for (const auto& a : args) qs.push_back(element(a, k));
    for (std::size_t i = 0; i < qs.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (qs[i] == qs[j])
          fail(args[i].where, "qubit " + show(args[i], k) + " is used twice in one call of '" + name.text + "'");
    emit(expand(*g, values, qs, name, 0), name);
  }
}

// Expands one call into qlasim gates.
Sequence Parser::expand(const GateDef& g, const std::vector<double>& values, const std::vector<Qubit>& qs,
                        const Token& where, int depth) {
  Sequence seq;
  if (g.native) {
    g.native->build(values, qs, seq);
    count(seq.gates.size(), where);
    return seq;
  }
  if (g.opaque)
    fail(where, "gate '" + g.name + "' is opaque (declared without a body), so qlasim cannot apply it");
  if (depth >= limits_.max_gate_call_depth)
    fail(where, "gate definitions call each other deeper than " + std::to_string(limits_.max_gate_call_depth) + " levels");
  gate_stack_.push_back(&g);
  for (const auto& op : g.body) {
    std::vector<Qubit> args;
    for (int a : op.args) args.push_back(qs[static_cast<std::size_t>(a)]);
    if (op.kind == BodyOp::Barrier) {
      seq.gates.push_back(gates::barrier(args));
      count(1, where);
      continue;
    }
    std::vector<double> inner;
    for (const auto& p : op.params) inner.push_back(value_of(*p, values, where));
    Sequence sub = expand(*op.gate, inner, args, where, depth + 1);
    seq.phase = add_angles(seq.phase, sub.phase);
    for (auto& gg : sub.gates) seq.gates.push_back(std::move(gg));
  }
  gate_stack_.pop_back();
  return seq;
}

void Parser::count(std::size_t n, const Token& where) {
  pending_ += n;
  if (ops_.size() + pending_ > limits_.max_operations)
    throw ResourceLimit(file_ + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) +
                        ": the circuit exceeds the limit of " + std::to_string(limits_.max_operations) + " operations");
}

void Parser::emit(Sequence seq, const Token& where) {
  pending_ = 0;
  for (auto& g : seq.gates) {
    if (condition_) g.condition = condition_;
    push(std::move(g), where);
  }
  if (!condition_) phase_ = add_angles(phase_, seq.phase);
}

void Parser::push(Gate g, const Token& where) {
  if (ops_.size() >= limits_.max_operations)
    throw ResourceLimit(file_ + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) +
                        ": the circuit exceeds the limit of " + std::to_string(limits_.max_operations) + " operations");
  ops_.push_back(std::move(g));
  where_.push_back({file_, where.line, where.column});
}

}  // namespace qlasim::qasm::detail::qasm2
