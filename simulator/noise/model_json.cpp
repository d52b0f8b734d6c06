// The JSON form of a noise model (docs/noise.md). Every error message names the JSON path.
#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "circuit/error.hpp"
#include "circuit/io.hpp"
#include "circuit/qasm/qasm.hpp"
#include "circuit/qasm/standard_gates.hpp"
#include "simulator/noise/model.hpp"

namespace qlasim::noise {
namespace {

using json = nlohmann::json;

// A problem at one JSON path; read_noise_model adds the source in front.
struct PathError {
  std::string path, what;
};

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw PathError{path, what}; }

std::string kind_of(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

void check_keys(const json& obj, const std::string& path, const std::set<std::string>& allowed) {
  for (const auto& [key, value] : obj.items()) {
    if (allowed.count(key)) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(path, "unknown key '" + key + "'; allowed: " + list);
  }
}

const json& member(const json& obj, const std::string& path, const char* key) {
  if (!obj.contains(key)) fail(path, std::string("missing key '") + key + "'");
  return obj.at(key);
}

double number(const json& j, const std::string& path) {
  if (!j.is_number()) fail(path, "is " + kind_of(j) + ", expected a number");
  return j.get<double>();
}

int qubit_index(const json& j, const std::string& path) {
  if (!j.is_number_integer() || j.get<long long>() < 0 || j.get<long long>() >= Circuit::kMaxQubits)
    fail(path, "is " + j.dump() + ", expected a qubit index 0.." + std::to_string(Circuit::kMaxQubits - 1));
  return j.get<int>();
}

const json& array(const json& j, const std::string& path) {
  if (!j.is_array()) fail(path, "is " + kind_of(j) + ", expected an array");
  return j;
}

// A complex number: a plain number, or [re, im].
cplx complex_entry(const json& j, const std::string& path) {
  if (j.is_number()) return {j.get<double>(), 0.0};
  if (j.is_array() && j.size() == 2 && j[0].is_number() && j[1].is_number()) return {j[0].get<double>(), j[1].get<double>()};
  fail(path, "is " + j.dump() + ", expected a number or [re, im]");
}

// A square matrix: a list of rows, each a list of entries.
Eigen::MatrixXcd matrix(const json& j, const std::string& path) {
  array(j, path);
  const auto rows = static_cast<Eigen::Index>(j.size());
  if (rows != 2 && rows != 4) fail(path, "has " + std::to_string(rows) + " rows, allowed 2 (1 qubit) or 4 (2 qubits)");
  Eigen::MatrixXcd m(rows, rows);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const std::string rp = path + "[" + std::to_string(r) + "]";
    const json& row = array(j[static_cast<std::size_t>(r)], rp);
    if (static_cast<Eigen::Index>(row.size()) != rows)
      fail(rp, "has " + std::to_string(row.size()) + " entries, the matrix has " + std::to_string(rows) + " rows");
    for (Eigen::Index c = 0; c < rows; ++c)
      m(r, c) = complex_entry(row[static_cast<std::size_t>(c)], rp + "[" + std::to_string(c) + "]");
  }
  return m;
}

// The names Gate::name() gives a unitary gate; a qerror may name them as they are, and the
// standard gates of the OpenQASM readers (circuit/qasm/standard_gates.hpp) as gate_name folds them.
const std::set<std::string>& gate_names() {
  static const std::set<std::string> names = [] {
    std::set<std::string> n = {"ccx", "ccz"};
    for (auto k = static_cast<int>(GateKind::I); k <= static_cast<int>(GateKind::Unitary); ++k) {
      const auto kind = static_cast<GateKind>(k);
      const std::string base(kind_name(kind));
      n.insert(base);
      n.insert(kind == GateKind::U ? "cu3" : "c" + base);
      n.insert("mc" + base);
    }
    return n;
  }();
  return names;
}

// Names of Qiskit instructions that no gate of a read circuit carries and no standard gate
// defines: the non-unitary ones (a qerror acts after unitary gates only; readout errors are
// roerrors) and Qiskit gates a program must define itself, whose definitions the reader expands.
// Qiskit's own models name them (errors on "measure" and "reset" in its tutorials), so they are
// accepted and attach nothing (docs/noise.md), where another unknown name is refused.
const std::set<std::string>& qiskit_uncharged_names() {
  static const std::set<std::string> names = {"measure", "reset", "barrier", "delay", "initialize", "ecr", "rzx", "ryy"};
  return names;
}

// The gate `name` stands for: a standard gate read as one gate is that gate (u3 -> u), one the
// reader expands into several keeps its name and so attaches nothing (its gates are charged as
// what they are). Refuses a name that is no gate at all, since it would attach nothing (a
// misspelt name).
std::string gate_name(const std::string& name, const std::string& path) {
  if (const qasm::StandardGate* g = qasm::find_standard_gate(name)) return g->gates.size() == 1 ? g->gates[0] : name;
  if (name == "*" || gate_names().count(name) || qiskit_uncharged_names().count(name)) return name;
  std::string list;
  for (auto k = static_cast<int>(GateKind::I); k <= static_cast<int>(GateKind::Unitary); ++k)
    list += (list.empty() ? "" : ", ") + std::string(kind_name(static_cast<GateKind>(k)));
  std::string aliases, uncharged;
  std::set<std::string> uncharged_names = qiskit_uncharged_names();
  for (const qasm::StandardGate& g : qasm::standard_gates()) {
    if (g.gates.size() != 1) uncharged_names.insert(std::string(g.name));
    else if (g.gates[0] != g.name) aliases += (aliases.empty() ? "" : ", ") + std::string(g.name) + " (" + g.gates[0] + ")";
  }
  for (const std::string& u : uncharged_names) uncharged += (uncharged.empty() ? "" : ", ") + u;
  fail(path, "is '" + name + "', which is no gate of the simulator, so it would attach nothing; allowed: \"*\", " + list +
                 "; each with one control as c<name> (cu3 for u), with two as ccx, ccz or mc<name>, with more as "
                 "mc<name>; the aliases " + aliases + "; and, attaching nothing, " + uncharged);
}

// The operations of an error. For a qerror every name is a gate (aliases folded); a roerror's
// are checked by readout_error.
std::vector<std::string> operations(const json& obj, const std::string& path, bool gates) {
  const std::string p = path + ".operations";
  const json& ops = array(member(obj, path, "operations"), p);
  if (ops.empty()) fail(p, "is empty; name at least one gate (or \"*\" for every gate)");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const std::string ip = p + "[" + std::to_string(i) + "]";
    if (!ops[i].is_string() || ops[i].get<std::string>().empty()) fail(ip, "is " + ops[i].dump() + ", expected a gate name");
    out.push_back(gates ? gate_name(ops[i].get<std::string>(), ip) : ops[i].get<std::string>());
  }
  return out;
}

std::vector<std::vector<Qubit>> gate_qubits(const json& obj, const std::string& path) {
  std::vector<std::vector<Qubit>> out;
  if (!obj.contains("gate_qubits")) return out;
  const std::string p = path + ".gate_qubits";
  const json& lists = array(obj.at("gate_qubits"), p);
  for (std::size_t i = 0; i < lists.size(); ++i) {
    const std::string lp = p + "[" + std::to_string(i) + "]";
    const json& l = array(lists[i], lp);
    if (l.empty()) fail(lp, "is empty, expected the qubits of one gate placement");
    std::vector<Qubit> q;
    for (std::size_t k = 0; k < l.size(); ++k) q.push_back(qubit_index(l[k], lp + "[" + std::to_string(k) + "]"));
    out.push_back(std::move(q));
  }
  return out;
}

// "channel": {"name": ..., parameters} -> the named channel.
Channel named_channel(const json& ch, const std::string& p) {
  if (!ch.is_object()) fail(p, "is " + kind_of(ch) + ", expected an object with a \"name\"");
  const json& name_j = member(ch, p, "name");
  if (!name_j.is_string()) fail(p + ".name", "is " + kind_of(name_j) + ", expected a channel name");
  const std::string name = name_j.get<std::string>();
  auto param = [&](const char* key) { return number(member(ch, p, key), p + "." + key); };
  if (name == "depolarizing") {
    check_keys(ch, p, {"name", "p", "num_qubits"});
    int k = 1;
    if (ch.contains("num_qubits")) {
      const json& nq = ch.at("num_qubits");
      if (!nq.is_number_integer() || (nq.get<long long>() != 1 && nq.get<long long>() != 2))
        fail(p + ".num_qubits", "is " + nq.dump() + ", allowed 1 or 2");
      k = nq.get<int>();
    }
    return depolarizing(param("p"), k);
  }
  if (name == "amplitude_damping") {
    check_keys(ch, p, {"name", "gamma"});
    return amplitude_damping(param("gamma"));
  }
  if (name == "phase_damping") {
    check_keys(ch, p, {"name", "lambda"});
    return phase_damping(param("lambda"));
  }
  if (name == "bit_flip" || name == "phase_flip") {
    check_keys(ch, p, {"name", "p"});
    return name == "bit_flip" ? bit_flip(param("p")) : phase_flip(param("p"));
  }
  if (name == "pauli") {
    check_keys(ch, p, {"name", "probabilities"});
    const json& probs = member(ch, p, "probabilities");
    if (!probs.is_object()) fail(p + ".probabilities", "is " + kind_of(probs) + ", expected an object {\"X\": p, ...}");
    std::map<std::string, double> m;
    for (const auto& [word, v] : probs.items()) m[word] = number(v, p + ".probabilities." + word);
    return pauli(m);
  }
  if (name == "thermal_relaxation") {
    check_keys(ch, p, {"name", "t1", "t2", "time"});
    return thermal_relaxation(param("t1"), param("t2"), param("time"));
  }
  fail(p + ".name", "is '" + name + "'; allowed depolarizing, amplitude_damping, phase_damping, bit_flip, phase_flip, "
                    "pauli, thermal_relaxation");
}

// A kraus instruction's operators on its "qubits" (the error's own qubits 0 and 1, as for gate
// instructions; qubits[0] is the least significant bit of the operators' index, Qiskit's order):
// on [0] or [0, 1] as given, on [1] a 2-qubit channel with the identity on qubit 0, on [1, 0]
// the 4x4 operators with their two qubits exchanged.
std::vector<Eigen::MatrixXcd> kraus_on_qubits(std::vector<Eigen::MatrixXcd> ops, const json& qs_j, const std::string& gp) {
  const std::string qp = gp + ".qubits";
  const json& qs = array(qs_j, qp);
  std::vector<int> q;
  for (std::size_t t = 0; t < qs.size(); ++t) {
    const std::string tp = qp + "[" + std::to_string(t) + "]";
    q.push_back(qubit_index(qs[t], tp));
    if (q.back() >= kMaxChannelQubits)
      fail(tp, "is " + std::to_string(q.back()) + "; an error's own qubits are 0 and 1 (it acts on at most 2)");
    for (std::size_t u = 0; u < t; ++u)
      if (q[u] == q.back()) fail(tp, "is " + std::to_string(q.back()) + " again; each qubit may be named once");
  }
  if (ops.empty()) fail(gp + ".params", "is empty, expected at least one Kraus operator");
  const Eigen::Index dim = ops[0].rows();
  if (dim != (Eigen::Index{1} << q.size()))
    fail(qp, "names " + std::to_string(q.size()) + " qubits, the operators are " + std::to_string(dim) + "x" +
                 std::to_string(dim) + " (allowed: 1 qubit for 2x2, 2 qubits for 4x4)");
  for (std::size_t i = 1; i < ops.size(); ++i)
    if (ops[i].rows() != dim)
      fail(gp + ".params[" + std::to_string(i) + "]", "is " + std::to_string(ops[i].rows()) + "x" +
                                                          std::to_string(ops[i].rows()) + ", params[0] is " +
                                                          std::to_string(dim) + "x" + std::to_string(dim));
  if (q == std::vector<int>{0} || q == std::vector<int>{0, 1}) return ops;
  for (auto& k : ops) {
    Eigen::MatrixXcd w = Eigen::MatrixXcd::Zero(4, 4);
    if (q == std::vector<int>{1}) {
      for (Eigen::Index r = 0; r < 4; ++r)  // index = q0 + 2 q1: K on bit 1, identity on bit 0
        for (Eigen::Index c = 0; c < 4; ++c)
          if ((r & 1) == (c & 1)) w(r, c) = k(r >> 1, c >> 1);
    } else {  // [1, 0]: bit 0 of the operators' index is qubit 1
      auto swap_bits = [](Eigen::Index i) { return ((i & 1) << 1) | ((i >> 1) & 1); };
      for (Eigen::Index r = 0; r < 4; ++r)
        for (Eigen::Index c = 0; c < 4; ++c) w(swap_bits(r), swap_bits(c)) = k(r, c);
    }
    k = std::move(w);
  }
  return ops;
}

// Qiskit's form: "instructions" (lists of gates) with "probabilities"; a "kraus" instruction
// carries its operators in "params".
Channel instruction_channel(const json& obj, const std::string& path) {
  const std::string ip = path + ".instructions", pp = path + ".probabilities";
  const json& ins = array(member(obj, path, "instructions"), ip);
  const json& probs = array(member(obj, path, "probabilities"), pp);
  if (ins.size() != probs.size() || ins.empty())
    fail(path, "has " + std::to_string(ins.size()) + " instructions and " + std::to_string(probs.size()) +
                   " probabilities; give one probability per instruction, at least one");
  // A lone "kraus" instruction (probability 1) is a Kraus channel; otherwise every instruction is a
  // list of gates and the error is their mixture.
  std::vector<double> p;
  std::vector<Circuit> unitaries;
  int width = 1;
  for (std::size_t i = 0; i < ins.size(); ++i) {
    const std::string ep = ip + "[" + std::to_string(i) + "]";
    p.push_back(number(probs[i], pp + "[" + std::to_string(i) + "]"));
    const json& list = array(ins[i], ep);
    std::vector<Gate> gates_here;
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::string gp = ep + "[" + std::to_string(k) + "]";
      const json& g = list[k];
      if (!g.is_object()) fail(gp, "is " + kind_of(g) + ", expected {\"name\": ..., \"qubits\": [...]}");
      check_keys(g, gp, {"name", "qubits", "params"});
      const json& nm = member(g, gp, "name");
      if (!nm.is_string()) fail(gp + ".name", "is " + kind_of(nm) + ", expected a gate name");
      const std::string name = nm.get<std::string>();
      if (name == "kraus") {
        if (ins.size() != 1 || list.size() != 1)
          fail(gp, "a kraus instruction must be the error's only instruction (or give the operators in \"operators\")");
        const json& ops = array(member(g, gp, "params"), gp + ".params");
        std::vector<Eigen::MatrixXcd> operators;
        for (std::size_t o = 0; o < ops.size(); ++o)
          operators.push_back(matrix(ops[o], gp + ".params[" + std::to_string(o) + "]"));
        if (p[0] != 1.0) fail(pp + "[0]", "is " + probs[0].dump() + ", a lone kraus instruction has probability 1");
        if (g.contains("qubits")) operators = kraus_on_qubits(std::move(operators), g.at("qubits"), gp);
        return Channel::kraus("kraus", std::move(operators));
      }
      const json& qs = array(member(g, gp, "qubits"), gp + ".qubits");
      std::string call = name;
      if (g.contains("params")) {
        const json& ps = array(g.at("params"), gp + ".params");
        call += "(";
        for (std::size_t t = 0; t < ps.size(); ++t) {
          std::ostringstream s;
          s.precision(17);
          s << number(ps[t], gp + ".params[" + std::to_string(t) + "]");
          call += (t ? "," : "") + s.str();
        }
        call += ")";
      }
      for (std::size_t t = 0; t < qs.size(); ++t) {
        const std::string qp = gp + ".qubits[" + std::to_string(t) + "]";
        const int q = qubit_index(qs[t], qp);
        if (q >= kMaxChannelQubits) fail(qp, "is " + std::to_string(q) + "; an error's own qubits are 0 and 1 (it acts on at most 2)");
        width = std::max(width, q + 1);
        call += (t ? ",q[" : " q[") + std::to_string(q) + "]";
      }
      Circuit one;
      try {
        one = qasm::parse("OPENQASM 2.0;\ninclude \"qelib1.inc\";\nqreg q[2];\n" + call + ";\n", gp, {});
      } catch (const Error& e) {
        fail(gp, std::string("is not a gate of qelib1.inc: ") + e.what());
      }
      for (const Gate& gg : one.ops()) gates_here.push_back(gg);
    }
    Circuit c(kMaxChannelQubits);
    for (const Gate& gg : gates_here) c.append(gg);
    unitaries.push_back(std::move(c));
  }
  std::vector<Circuit> narrowed;
  for (const Circuit& c : unitaries) {
    Circuit n(width);
    for (const Gate& g : c.ops()) n.append(g);
    narrowed.push_back(std::move(n));
  }
  return Channel::mixture("instructions", std::move(p), std::move(narrowed));
}

QuantumError quantum_error(const json& obj, const std::string& path) {
  check_keys(obj, path, {"type", "id", "operations", "gate_qubits", "channel", "operators", "instructions", "probabilities"});
  QuantumError e{operations(obj, path, true), gate_qubits(obj, path), depolarizing(0.0), path};
  const int forms = (obj.contains("channel") ? 1 : 0) + (obj.contains("operators") ? 1 : 0) +
                    (obj.contains("instructions") ? 1 : 0);
  if (forms != 1) fail(path, "give exactly one of \"channel\", \"operators\" (Kraus) or \"instructions\"");
  try {
    if (obj.contains("channel")) {
      e.channel = named_channel(obj.at("channel"), path + ".channel");
    } else if (obj.contains("operators")) {
      const std::string p = path + ".operators";
      const json& ops = array(obj.at("operators"), p);
      if (ops.empty()) fail(p, "is empty, expected at least one Kraus operator");
      std::vector<Eigen::MatrixXcd> k;
      for (std::size_t i = 0; i < ops.size(); ++i) k.push_back(matrix(ops[i], p + "[" + std::to_string(i) + "]"));
      for (std::size_t i = 1; i < k.size(); ++i)
        if (k[i].rows() != k[0].rows())
          fail(p + "[" + std::to_string(i) + "]", "is " + std::to_string(k[i].rows()) + "x" + std::to_string(k[i].rows()) +
                                                      ", operators[0] is " + std::to_string(k[0].rows()) + "x" +
                                                      std::to_string(k[0].rows()));
      e.channel = Channel::kraus("kraus", std::move(k));
    } else {
      e.channel = instruction_channel(obj, path);
    }
  } catch (const InvalidArgument& err) {
    fail(path, err.what());
  }
  for (std::size_t i = 0; i < e.gate_qubits.size(); ++i)
    if (e.channel.num_qubits() > 1 && static_cast<int>(e.gate_qubits[i].size()) != e.channel.num_qubits())
      fail(path + ".gate_qubits[" + std::to_string(i) + "]", "names " + std::to_string(e.gate_qubits[i].size()) +
                                                                  " qubits, the channel acts on " +
                                                                  std::to_string(e.channel.num_qubits()));
  return e;
}

ReadoutAttachment readout_error(const json& obj, const std::string& path) {
  check_keys(obj, path, {"type", "id", "operations", "gate_qubits", "probabilities"});
  const std::vector<std::string> ops = operations(obj, path, false);
  if (ops != std::vector<std::string>{"measure"}) fail(path + ".operations", "a roerror applies to [\"measure\"] only");
  const std::string p = path + ".probabilities";
  const json& rows = array(member(obj, path, "probabilities"), p);
  if (rows.size() != 2) fail(p, "has " + std::to_string(rows.size()) + " rows; only 1-qubit readout errors (2x2) are supported");
  double m[2][2];
  for (std::size_t r = 0; r < 2; ++r) {
    const std::string rp = p + "[" + std::to_string(r) + "]";
    const json& row = array(rows[r], rp);
    if (row.size() != 2) fail(rp, "has " + std::to_string(row.size()) + " entries, expected 2");
    for (std::size_t c = 0; c < 2; ++c) m[r][c] = number(row[c], rp + "[" + std::to_string(c) + "]");
  }
  ReadoutAttachment a;
  a.where = path;
  try {
    a.error = ReadoutError::from(m[0][0], m[0][1], m[1][0], m[1][1]);
  } catch (const InvalidArgument& err) {
    fail(p, err.what());
  }
  for (const auto& q : gate_qubits(obj, path)) {
    if (q.size() != 1) fail(path + ".gate_qubits", "lists of one qubit each are expected for a readout error");
    a.qubits.push_back(q[0]);
  }
  return a;
}

// Refuses an object key given twice (nlohmann keeps the last one silently): a parse callback
// that keeps one frame per open object or array, with its JSON path, the keys seen and the index
// of its next element. It also knows where the parser is when a number overflows.
class DuplicateKeyCheck {
 public:
  bool operator()(json::parse_event_t event, const json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        frames_.push_back({child_path(), event == json::parse_event_t::array_start, {}, 0, {}});
        break;
      case json::parse_event_t::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second)
          fail(f.path.empty() ? "(top level)" : f.path,
               "key '" + f.key + "' is given twice; each key may appear once (JSON readers disagree on which one counts)");
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        done_child();
        break;
      case json::parse_event_t::value:
        done_child();
        break;
    }
    return true;
  }
  // The path of the value being read now ("(top level)" outside every object).
  std::string where() const {
    const std::string p = frames_.empty() ? std::string() : child_path();
    return p.empty() ? "(top level)" : p;
  }

 private:
  struct Frame {
    std::string path;
    bool is_array;
    std::set<std::string> keys;
    std::size_t next;  // arrays: index of the next element
    std::string key;   // objects: the last key
  };
  std::string child_path() const {
    if (frames_.empty()) return "";
    const Frame& f = frames_.back();
    if (f.is_array) return f.path + "[" + std::to_string(f.next) + "]";
    return f.path.empty() ? f.key : f.path + "." + f.key;
  }
  void done_child() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().next;
  }
  std::vector<Frame> frames_;
};

}  // namespace

NoiseModel read_noise_model(const std::string& text, const std::string& source) {
  const std::string prefix = "noise model '" + source + "': ";
  json doc;
  DuplicateKeyCheck check;
  try {
    doc = json::parse(text, [&check](int, json::parse_event_t event, json& parsed) { return check(event, parsed); });
  } catch (const json::parse_error& e) {
    throw InvalidArgument(prefix + "not valid JSON: " + e.what());
  } catch (const json::out_of_range& e) {
    // A number beyond a double (1e999): the parser stops before the value is reported, so `check`
    // still points at it.
    std::string what = e.what();  // "[json.exception.out_of_range.406] number overflow parsing '1e999'"
    if (const auto at = what.find("] "); what.front() == '[' && at != std::string::npos) what.erase(0, at + 2);
    throw InvalidArgument(prefix + check.where() + ": " + what + "; numbers must fit in a double");
  } catch (const PathError& e) {
    throw InvalidArgument(prefix + e.path + ": " + e.what);
  }
  NoiseModel model;
  model.set_source(source);
  try {
    if (!doc.is_object()) fail("(top level)", "is " + kind_of(doc) + ", expected an object with \"errors\"");
    check_keys(doc, "(top level)", {"errors", "basis", "x90_gates"});
    if (doc.contains("basis")) {
      const json& b = doc.at("basis");
      if (!b.is_string() || (b.get<std::string>() != "native" && b.get<std::string>() != "cx-u"))
        fail("basis", "is " + b.dump() + ", allowed \"native\" or \"cx-u\"");
      model.set_basis(basis_from_name(b.get<std::string>()));
    }
    if (doc.contains("x90_gates")) array(doc.at("x90_gates"), "x90_gates");  // Qiskit writes it; no meaning here
    const json& errors = array(member(doc, "(top level)", "errors"), "errors");
    std::string readout_all;                 // the roerror on every qubit, if any
    std::map<Qubit, std::string> readout_on;  // qubit -> the roerror naming it
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const std::string path = "errors[" + std::to_string(i) + "]";
      const json& e = errors[i];
      if (!e.is_object()) fail(path, "is " + kind_of(e) + ", expected an object");
      const json& type = member(e, path, "type");
      const std::string t = type.is_string() ? type.get<std::string>() : "";
      if (t == "qerror") {
        model.add(quantum_error(e, path));
      } else if (t == "roerror") {
        ReadoutAttachment r = readout_error(e, path);
        // One readout error per qubit: a second one would silently replace the first.
        if (r.qubits.empty()) {
          if (!readout_all.empty())
            fail(path, "is a second readout error on every qubit (" + readout_all +
                           " is one already); give one roerror without gate_qubits at most");
          readout_all = path;
        }
        for (std::size_t k = 0; k < r.qubits.size(); ++k) {
          const auto [it, fresh] = readout_on.emplace(r.qubits[k], path);
          if (!fresh)
            fail(path + ".gate_qubits[" + std::to_string(k) + "]",
                 "is qubit " + std::to_string(r.qubits[k]) + ", which has a readout error already (" + it->second +
                     "); give one roerror per qubit");
        }
        model.add(std::move(r));
      } else {
        fail(path + ".type", "is " + type.dump() + ", allowed \"qerror\" or \"roerror\"");
      }
    }
  } catch (const PathError& e) {
    throw InvalidArgument(prefix + e.path + ": " + e.what);
  }
  return model;
}

NoiseModel read_noise_model_file(const std::string& path) {
  // Files, FIFOs (--noise <(gen)) and "-" (standard input); the read is bounded (64 MiB).
  if (const std::string kind = path == "-" ? "" : unreadable_kind(path); !kind.empty())
    throw InvalidArgument("noise model '" + path + "' is " + kind + "; allowed: a file, a FIFO or - (standard input)");
  return read_noise_model(qasm::read_source(path, std::size_t{64} << 20), path);
}

}  // namespace qlasim::noise
