// The OpenQASM 2.0 reader: statements other than gates. Register declarations, qubit and bit
// operands (with broadcasting over registers), measure, reset, barrier and if.
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "circuit/qasm/parser2_internal.hpp"

namespace qlasim::qasm::detail::qasm2 {

void Parser::declare_register(bool quantum) {
  const Token kw = next();
  const Token name = expect_identifier(quantum ? "a quantum register name" : "a classical register name");
  expect("[");
  const Token size_tok = peek();
  const int size = register_size();
  expect("]");
  expect(";");
  check_new_name(name);
  if (gate_depth_ > 0) fail(kw, "registers must be declared at the top level");
  int& total = quantum ? num_qubits_ : num_clbits_;
  const int max = quantum ? Circuit::kMaxQubits : Circuit::kMaxClbits;
  if (size > max - total)
    fail(size_tok, std::string(quantum ? "qubit" : "classical bit") + " register '" + name.text + "' of size " +
                       std::to_string(size) + " makes " + std::to_string(static_cast<long long>(total) + size) +
                       (quantum ? " qubits" : " classical bits") + ", allowed at most " + std::to_string(max));
  (quantum ? qregs_ : cregs_)[name.text] = Register{total, size};
  total += size;
}

int Parser::register_size() {
  const Token& t = peek();
  if (t.kind != Tok::Integer) fail(t, "expected a register size (a positive integer), found " + describe(t));
  next();
  const auto v = parse_uint(t);
  if (!v || *v == 0 || *v > static_cast<unsigned long long>(Circuit::kMaxClbits))
    fail(t, "register size " + t.text + " is out of range, allowed 1.." + std::to_string(Circuit::kMaxClbits));
  return static_cast<int>(*v);
}

Operand Parser::operand(bool quantum) {
  Operand o;
  o.where = peek();
  const Token name = expect_identifier(quantum ? "a qubit or quantum register" : "a classical bit or register");
  o.name = name.text;
  const auto& regs = quantum ? qregs_ : cregs_;
  const auto it = regs.find(name.text);
  if (it == regs.end()) {
    if (failed_names_.count(name.text)) throw Suppressed{};
    const auto& other = quantum ? cregs_ : qregs_;
    if (other.count(name.text))
      fail(name, "'" + name.text + "' is a " + (quantum ? "classical" : "quantum") + " register, expected a " +
                     (quantum ? "quantum" : "classical") + " one");
    fail(name, std::string("undefined ") + (quantum ? "quantum" : "classical") + " register '" + name.text + "'");
  }
  o.reg = &it->second;
  if (accept("[")) {
    const Token& i = peek();
    if (i.kind != Tok::Integer) {
      if (i.kind == Tok::Symbol && i.text == ":") not_supported(i, "a range index");
      fail(i, "expected an index (a non-negative integer), found " + describe(i));
    }
    next();
    if (is_symbol(":") || is_symbol(",")) not_supported(peek(), "indexing with a range or a list");
    expect("]");
    const auto v = parse_uint(i);
    if (!v || *v >= static_cast<unsigned long long>(o.reg->size))
      fail(i, "index " + i.text + " is out of range for register '" + o.name + "' of size " + std::to_string(o.reg->size) +
                  ", allowed 0.." + std::to_string(o.reg->size - 1));
    o.index = static_cast<long long>(*v);
  }
  return o;
}

int Parser::element(const Operand& o, int k) { return o.reg->offset + (o.index >= 0 ? static_cast<int>(o.index) : k); }

std::string Parser::show(const Operand& o, int k) {
  return o.name + "[" + std::to_string(o.index >= 0 ? o.index : k) + "]";
}

// The broadcast width of a list of operands: 1 if all are single elements, else the common
// register size (a size mismatch is an error at the offending operand).
int Parser::broadcast(const std::vector<Operand>& ops) {
  int width = 1;
  const Operand* first = nullptr;
  for (const auto& o : ops) {
    if (o.index >= 0) continue;
    if (!first) {
      first = &o;
      width = o.reg->size;
    } else if (o.reg->size != width) {
      fail(o.where, "register '" + o.name + "' has size " + std::to_string(o.reg->size) + " but '" + first->name +
                        "' has size " + std::to_string(width) + "; registers used together must have the same size");
    }
  }
  return width;
}

void Parser::measure() {
  const Token kw = next();
  const Operand q = operand(true);
  expect("->");
  const Operand c = operand(false);
  expect(";");
  const int qn = q.index >= 0 ? 1 : q.reg->size;
  const int cn = c.index >= 0 ? 1 : c.reg->size;
  auto what = [](const Operand& o, const char* one, const char* many) {
    if (o.index >= 0) return std::string(one) + " '" + show(o, 0) + "'";
    return std::string(many) + " register '" + o.name + "'";
  };
  if ((q.index < 0) != (c.index < 0))
    fail(c.where, "measure: cannot measure " + what(q, "qubit", "quantum") + " into " + what(c, "bit", "classical") +
                      "; measure a qubit into a bit or a register into a register of the same size");
  if (qn != cn)
    fail(c.where, "measure: quantum register '" + q.name + "' has " + std::to_string(qn) + " qubit" +
                      (qn == 1 ? "" : "s") + " but classical register '" + c.name + "' has " + std::to_string(cn) +
                      " bit" + (cn == 1 ? "" : "s") + "; registers measured together must have the same size");
  for (int k = 0; k < qn; ++k) {
    Gate g = gates::measure(element(q, k), element(c, k));
    if (condition_) g.condition = condition_;
    push(std::move(g), kw);
  }
}

void Parser::reset() {
  const Token kw = next();
  const Operand q = operand(true);
  expect(";");
  const int n = q.index >= 0 ? 1 : q.reg->size;
  for (int k = 0; k < n; ++k) {
    Gate g = gates::reset(element(q, k));
    if (condition_) g.condition = condition_;
    push(std::move(g), kw);
  }
}

void Parser::barrier() {
  const Token kw = next();
  if (is_symbol(";")) fail(peek(), "expected a qubit or register after 'barrier', found ';'");
  std::vector<Qubit> qs;
  do {
    const Operand o = operand(true);
    const int n = o.index >= 0 ? 1 : o.reg->size;
    for (int k = 0; k < n; ++k)
      if (std::find(qs.begin(), qs.end(), element(o, k)) == qs.end()) qs.push_back(element(o, k));
  } while (accept(","));
  expect(";");
  push(gates::barrier(qs), kw);
}

void Parser::if_statement() {
  const Token kw = next();
  if (condition_) fail(kw, "nested 'if' is not supported");
  expect("(");
  const Token name = expect_identifier("a classical register");
  const auto it = cregs_.find(name.text);
  if (it == cregs_.end() && failed_names_.count(name.text)) throw Suppressed{};
  if (it == cregs_.end()) fail(name, "undefined classical register '" + name.text + "'");
  const Register& r = it->second;
  const int size = r.size;
  if (is_symbol("[")) fail(peek(), "OpenQASM 2.0 compares a whole register: expected '==', found '['");
  expect("==");
  const Token& vt = peek();
  if (vt.kind != Tok::Integer) fail(vt, "expected an integer to compare with, found " + describe(vt));
  next();
  expect(")");
  const auto value = parse_uint(vt);
  if (size > 64) fail(name, "register '" + name.text + "' has " + std::to_string(size) + " bits; 'if' compares at most 64");
  if (!value || (size < 64 && (*value >> size) != 0))
    fail(vt, "value " + vt.text + " does not fit in the " + std::to_string(size) + " bit" + (size == 1 ? "" : "s") +
                 " of '" + name.text + "'");
  condition_ = Condition{r.offset, size, *value};
  struct Reset {
    std::optional<Condition>& c;
    ~Reset() { c.reset(); }
  } reset_condition{condition_};
  const Token& t = peek();
  if (t.kind == Tok::Identifier && (t.text == "if" || t.text == "gate" || t.text == "qreg" || t.text == "creg" ||
                                    t.text == "include" || t.text == "opaque"))
    fail(t, "expected a quantum operation after 'if (...)', found '" + t.text + "'");
  quantum_statement();
}

}  // namespace qlasim::qasm::detail::qasm2
