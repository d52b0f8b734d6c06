// The JSON noise model: what it reads, where it attaches channels, and every bad model's message.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "circuit/error.hpp"
#include "circuit/qasm/qasm.hpp"
#include "circuit/qasm/standard_gates.hpp"
#include "qasm/test_helpers.hpp"
#include "simulator/noise/density_matrix.hpp"
#include "simulator/noise/model.hpp"
#include "simulator/noise/trajectory.hpp"

namespace qlasim::noise {
namespace {

std::string message_of(const std::string& text) {
  try {
    read_noise_model(text, "m.json");
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(NoiseModelJson, ReadsEveryFormAndAttachesWhereItSays) {
  const NoiseModel m = read_noise_model(R"({
    "basis": "native",
    "x90_gates": [],
    "errors": [
      {"type": "qerror", "operations": ["h"], "channel": {"name": "depolarizing", "p": 0.01}},
      {"type": "qerror", "operations": ["cx"], "gate_qubits": [[0, 1]],
       "channel": {"name": "depolarizing", "p": 0.02, "num_qubits": 2}},
      {"type": "qerror", "operations": ["x"], "operators": [[[1, 0], [0, [0.8, 0]]], [[0, 0.6], [0, 0]]]},
      {"type": "qerror", "operations": ["cz"], "channel": {"name": "amplitude_damping", "gamma": 0.1}},
      {"type": "qerror", "operations": ["y"], "instructions": [[{"name": "id", "qubits": [0]}], [{"name": "z", "qubits": [0]}]],
       "probabilities": [0.9, 0.1]},
      {"type": "roerror", "operations": ["measure"], "probabilities": [[0.9, 0.1], [0.2, 0.8]], "gate_qubits": [[1]]}
    ]})",
                                        "m.json");
  EXPECT_EQ(m.after(gates::h(2)).size(), 1u);
  EXPECT_EQ(m.after(gates::h(2))[0].channel->name(), "depolarizing");
  EXPECT_EQ(m.after(gates::cx(0, 1)).size(), 1u);   // 2-qubit channel on qubits [control, target]
  EXPECT_EQ(m.after(gates::cx(0, 1))[0].qubits, (std::vector<Qubit>{0, 1}));
  EXPECT_TRUE(m.after(gates::cx(1, 0)).empty());    // gate_qubits names [0, 1] only
  EXPECT_EQ(m.after(gates::cz(2, 3)).size(), 2u);   // a 1-qubit channel after a 2-qubit gate: on each qubit
  EXPECT_EQ(m.after(gates::x(0))[0].channel->name(), "kraus");
  EXPECT_TRUE(m.after(gates::y(0))[0].channel->is_mixture());
  EXPECT_TRUE(m.after(gates::s(0)).empty());
  ASSERT_TRUE(m.readout(1));
  EXPECT_DOUBLE_EQ(m.readout(1)->p[1][0], 0.2);
  EXPECT_FALSE(m.readout(0));
  Circuit c(2);
  c.append(gates::s(0));
  EXPECT_FALSE(m.is_noiseless_for(c));  // qubit 1 has a readout error
  Circuit c1(1);
  c1.append(gates::s(0));
  EXPECT_TRUE(m.is_noiseless_for(c1));
}

TEST(NoiseModelJson, CxUBasisChargesTheDecomposedCircuit) {
  const NoiseModel m = read_noise_model(
      R"({"basis": "cx-u", "errors": [{"type": "qerror", "operations": ["cx"], "channel": {"name": "bit_flip", "p": 0.1}}]})",
      "m.json");
  Circuit c(3);
  c.append(gates::ccx(0, 1, 2));
  const NoisyCircuit nc(c, m);
  std::size_t channels = 0;
  for (std::size_t i = 0; i < nc.circuit().size(); ++i) channels += nc.after(i).size();
  EXPECT_EQ(channels, 2 * 6u);  // the Toffoli's 6 cx, a 1-qubit channel on both qubits of each
  const NoisyCircuit native(c, NoiseModel{});
  EXPECT_EQ(native.circuit().size(), 1u);
}

TEST(NoiseModelJson, EveryBadModelNamesItsPathAndTheProblem) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"{", "noise model 'm.json': not valid JSON"},
      {"[]", "(top level): is an array, expected an object"},
      {R"({"errors": [], "extra": 1})", "(top level): unknown key 'extra'"},
      {R"({})", "(top level): missing key 'errors'"},
      {R"({"basis": "clifford-t", "errors": []})", "basis: is \"clifford-t\", allowed \"native\" or \"cx-u\""},
      {R"({"errors": [{"type": "qerr", "operations": ["h"]}]})", "errors[0].type: is \"qerr\", allowed \"qerror\" or \"roerror\""},
      {R"({"errors": [{"type": "qerror", "operations": [], "channel": {"name": "bit_flip", "p": 0.1}}]})",
       "errors[0].operations: is empty"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"]}]})", "errors[0]: give exactly one of"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "channel": {"name": "bit_flip", "p": 0.1}, "probabilty": 1}]})",
       "errors[0]: unknown key 'probabilty'"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "channel": {"name": "bit_flip", "p": 1.1}}]})",
       "errors[0]: channel 'bit_flip': p is 1.1, allowed [0, 1]"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "channel": {"name": "bit_flip", "q": 0.1}}]})",
       "errors[0].channel: unknown key 'q'"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "channel": {"name": "bit_flip"}}]})",
       "errors[0].channel: missing key 'p'"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "channel": {"name": "bitflip", "p": 0.1}}]})",
       "errors[0].channel.name: is 'bitflip'; allowed depolarizing"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "channel": {"name": "thermal_relaxation", "t1": 10, "t2": 30, "time": 1}}]})",
       "errors[0]: channel 'thermal_relaxation': T2 (30) exceeds 2 T1 (20)"},
      {R"({"errors": [{"type": "roerror", "operations": ["measure"], "probabilities": [[0.9, 0.1]]}]})",
       "errors[0].probabilities: has 1 rows"},
      {R"({"errors": [{"type": "roerror", "operations": ["measure"], "probabilities": [[0.9, 0.2], [0, 1]]}]})",
       "errors[0].probabilities: channel 'readout_error': row 0 (qubit in |0>) sums to 1.1"},
      {R"({"errors": [{"type": "roerror", "operations": ["h"], "probabilities": [[1, 0], [0, 1]]}]})",
       "errors[0].operations: a roerror applies to [\"measure\"] only"},
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "gate_qubits": [[-1]], "channel": {"name": "bit_flip", "p": 0.1}}]})",
       "errors[0].gate_qubits[0][0]: is -1, expected a qubit index"},
      // the path of a bad operator, the third error of the list
      {R"({"errors": [{"type": "qerror", "operations": ["h"], "channel": {"name": "bit_flip", "p": 0.1}},
                      {"type": "qerror", "operations": ["h"], "channel": {"name": "bit_flip", "p": 0.1}},
                      {"type": "qerror", "operations": ["x"], "operators": [[[1, 0]], [[0, 1], [1, 0]]]}]})",
       "noise model 'm.json': errors[2].operators[0]: has 1 rows, allowed 2 (1 qubit) or 4 (2 qubits)"},
      {R"({"errors": [{"type": "qerror", "operations": ["x"], "operators": [[[1, 0], [0, "a"]]]}]})",
       "errors[0].operators[0][1][1]: is \"a\", expected a number or [re, im]"},
      {R"({"errors": [{"type": "qerror", "operations": ["x"], "operators": [[[1, 0], [0, 0.5]]]}]})",
       "errors[0]: channel 'kraus': sum of K^dagger K differs from I by 0.75"},
      {R"({"errors": [{"type": "qerror", "operations": ["x"], "operators": [[[1, 0], [0, 1]], [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]]}]})",
       "errors[0].operators[1]: is 4x4, operators[0] is 2x2"},
      {R"({"errors": [{"type": "qerror", "operations": ["y"], "instructions": [[{"name": "zz", "qubits": [0]}]], "probabilities": [1]}]})",
       "errors[0].instructions[0][0]: is not a gate of qelib1.inc"},
      {R"({"errors": [{"type": "qerror", "operations": ["y"], "instructions": [[{"name": "x", "qubits": [0]}]], "probabilities": [0.5, 0.5]}]})",
       "errors[0]: has 1 instructions and 2 probabilities"},
      {R"({"errors": [{"type": "qerror", "operations": ["y"], "instructions": [[{"name": "x", "qubits": [0]}], [{"name": "id", "qubits": [0]}]], "probabilities": [0.5, 0.6]}]})",
       "errors[0]: channel 'instructions': the probabilities sum to 1.1"},
      {R"({"errors": [{"type": "qerror", "operations": ["cx"], "gate_qubits": [[0]], "channel": {"name": "depolarizing", "p": 0.1, "num_qubits": 2}}]})",
       "errors[0].gate_qubits[0]: names 1 qubits, the channel acts on 2"},
  };
  for (const auto& [text, wanted] : bad) {
    const std::string m = message_of(text);
    EXPECT_NE(m.find(wanted), std::string::npos) << "model: " << text << "\ngot: " << m << "\nwanted: " << wanted;
  }
  // A 2-qubit channel after a 1-qubit gate is found when a circuit meets it.
  const NoiseModel m = read_noise_model(
      R"({"errors": [{"type": "qerror", "operations": ["*"], "channel": {"name": "depolarizing", "p": 0.1, "num_qubits": 2}}]})",
      "m.json");
  try {
    m.after(gates::h(0));
    ADD_FAILURE() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("noise model 'm.json': errors[0]: a 2-qubit channel is attached to 'h', a gate on 1 qubits"),
              std::string::npos)
        << e.what();
  }
}

// The probabilities of `c` on the exact density matrix under `model_text`.
std::vector<double> exact(const Circuit& c, const std::string& model_text) {
  const NoiseModel m = read_noise_model(model_text, "m.json");
  const NoisyCircuit nc(c, m);
  DensityMatrix rho(nc.circuit().num_qubits());
  nc.run_density(rho);
  return rho.probabilities();
}

// OpenQASM / Qiskit names are folded as the circuit reader folds them (u3 is read as u, u1 as p,
// ...), so a Qiskit model's names attach; a name that is no gate is refused, never ignored.
TEST(NoiseModelJson, GateAliasesAttachAndUnknownNamesAreRefused) {
  const NoiseModel m = read_noise_model(R"({"errors": [
      {"type": "qerror", "operations": ["u3", "u1", "CX", "cphase", "u0", "c3x"], "channel": {"name": "bit_flip", "p": 0.1}}]})",
                                        "m.json");
  EXPECT_EQ(m.errors()[0].operations, (std::vector<std::string>{"u", "p", "cx", "cp", "id", "mcx"}));
  EXPECT_EQ(m.after(gates::u(0.1, 0.2, 0.3, 0)).size(), 1u);
  EXPECT_EQ(m.after(gates::p(0.4, 0)).size(), 1u);
  EXPECT_EQ(m.after(gates::cx(0, 1)).size(), 2u);
  EXPECT_EQ(m.after(gates::cp(0.4, 0, 1)).size(), 2u);
  EXPECT_EQ(m.after(gates::mcx({0, 1, 2}, 3)).size(), 4u);
  EXPECT_TRUE(m.after(gates::h(0)).empty());
  // u3(pi, 0, pi) = X, then full amplitude damping named by its Qiskit name: back to |0>.
  Circuit c(1);
  c.append(gates::u(std::numbers::pi, 0, std::numbers::pi, 0));
  const auto p = exact(c, R"({"errors": [{"type": "qerror", "operations": ["u3"], "channel": {"name": "amplitude_damping", "gamma": 1}}]})");
  EXPECT_NEAR(p[0], 1.0, 1e-12);
  // Every Gate::name() of a unitary gate is accepted as it is.
  for (const char* name : {"id", "x", "sxdg", "u2", "swap", "unitary", "cu3", "ch", "ccx", "ccz", "mcz", "mcp", "cswap", "*"})
    EXPECT_NO_THROW(read_noise_model(std::string(R"({"errors": [{"type": "qerror", "operations": [")") + name +
                                         R"("], "channel": {"name": "bit_flip", "p": 0.1}}]})",
                                     "m.json"))
        << name;
  const std::string typo = message_of(
      R"({"errors": [{"type": "qerror", "operations": ["h", "hadamard"], "channel": {"name": "depolarizing", "p": 1}}]})");
  EXPECT_NE(typo.find("noise model 'm.json': errors[0].operations[1]: is 'hadamard', which is no gate of the simulator, "
                      "so it would attach nothing; allowed: \"*\", id, x, y, z, h"),
            std::string::npos)
      << typo;
  EXPECT_NE(typo.find("u3 (u)"), std::string::npos) << typo;
  // Qiskit instructions no read circuit carries (its tutorials put errors on measure and reset)
  // load and attach nothing; the model's other errors still attach.
  const NoiseModel q = read_noise_model(
      R"({"errors": [{"type": "qerror", "operations": ["measure", "reset", "delay", "ecr", "rzz"], "channel": {"name": "bit_flip", "p": 0.1}},
                     {"type": "qerror", "operations": ["x"], "channel": {"name": "bit_flip", "p": 0.1}}]})",
      "m.json");
  EXPECT_EQ(q.after(gates::x(0)).size(), 1u);
  EXPECT_TRUE(q.after(gates::h(0)).empty());
  EXPECT_TRUE(q.after(gates::cx(0, 1)).empty());
}

// Every standard gate name of the OpenQASM readers (circuit/qasm/standard_gates.hpp) means what a
// call of it becomes: one gate charges that gate (u3 charges u), a name the reader expands into
// several gates loads and attaches nothing to them.
TEST(NoiseModelJson, EveryStandardGateNameMeansWhatTheReaderMakesOfIt) {
  for (const qasm::StandardGate& g : qasm::standard_gates()) {
    const std::string name(g.name);
    const NoiseModel m = read_noise_model(R"({"errors": [{"type": "qerror", "operations": [")" + name +
                                              R"("], "channel": {"name": "bit_flip", "p": 0.1}}]})",
                                          "m.json");
    const Circuit c = qasm::parse(qasm_test::standard_call(g, g.in_qasm2 ? 2 : 3));
    if (g.gates.size() == 1) {
      EXPECT_EQ(m.errors()[0].operations, std::vector<std::string>{g.gates[0]}) << name;
      for (const Gate& gate : c.ops()) EXPECT_FALSE(m.after(gate).empty()) << name;
    } else {
      EXPECT_EQ(m.errors()[0].operations, std::vector<std::string>{name}) << name;
      EXPECT_TRUE(m.is_noiseless_for(c)) << name;
    }
  }
}

// A standard gate the reader expands (rzz: cx, rz, cx) is charged as the gates it becomes, not by
// its own name (docs/noise.md).
TEST(NoiseModelJson, AnExpandedStandardGateIsChargedAsItsGates) {
  ASSERT_GT(qasm::find_standard_gate("rzz")->gates.size(), 1u);
  const Circuit c = qasm::parse(qasm_test::header2() + "qreg q[2];\nx q[0];\nx q[1];\nrzz(0.3) q[0],q[1];\n");
  auto damped_after = [&](const std::string& name) {
    return exact(c, R"({"errors": [{"type": "qerror", "operations": [")" + name +
                        R"("], "channel": {"name": "amplitude_damping", "gamma": 1}}]})");
  };
  EXPECT_NEAR(damped_after("rzz")[3], 1.0, 1e-12);  // nothing attached: rzz only turns |11>'s phase
  EXPECT_NEAR(damped_after("cx")[0], 1.0, 1e-12);   // both qubits relax after the first cx, rz and cx keep |00>
}

// A kraus instruction acts on its "qubits", the error's own qubits as for gate instructions: on
// [1] after cx it is on the target only.
TEST(NoiseModelJson, KrausInstructionActsOnItsQubits) {
  Circuit c(2);
  c.append(gates::x(0));
  c.append(gates::cx(0, 1));  // |11>
  const std::string damping = R"("params": [[[1, 0], [0, 0]], [[0, 1], [0, 0]]]}]], "probabilities": [1]}]})";
  const std::string head = R"({"errors": [{"type": "qerror", "operations": ["cx"], "instructions": [[{"name": "kraus", )";
  auto on = [&](const std::string& qubits) { return exact(c, head + R"("qubits": )" + qubits + ", " + damping); };
  const std::vector<double> q1 = on("[1]");  // the target relaxes, the control stays: |01>, index 1
  EXPECT_NEAR(q1[1], 1.0, 1e-12);
  EXPECT_NEAR(q1[3], 0.0, 1e-12);
  const std::vector<double> q0 = on("[0]");  // a 1-qubit channel after a 2-qubit gate: on each qubit
  EXPECT_NEAR(q0[0], 1.0, 1e-12);
  // The same as a gate instruction would place it: x on [1] flips the target.
  EXPECT_NEAR(exact(c, R"({"errors": [{"type": "qerror", "operations": ["cx"], "instructions": [[{"name": "x", "qubits": [1]}]], "probabilities": [1]}]})")[1],
              1.0, 1e-12);
  // 4x4 operators on [1, 0]: their qubit 0 (the low bit of their index) is the gate's second. One
  // unitary operator, x on that qubit, flips the target on [1, 0] and the control on [0, 1].
  const std::string x_on_first = R"("params": [[[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]]]}]], "probabilities": [1]}]})";
  EXPECT_NEAR(exact(c, head + R"("qubits": [1, 0], )" + x_on_first)[1], 1.0, 1e-12);
  EXPECT_NEAR(exact(c, head + R"("qubits": [0, 1], )" + x_on_first)[2], 1.0, 1e-12);
  EXPECT_NE(message_of(head + R"("qubits": [0, 1], )" + damping).find(
                "errors[0].instructions[0][0].qubits: names 2 qubits, the operators are 2x2"),
            std::string::npos);
  EXPECT_NE(message_of(head + R"("qubits": [2], )" + damping).find("errors[0].instructions[0][0].qubits[0]: is 2"),
            std::string::npos);
}

// nlohmann keeps the last of two equal keys silently; the reader refuses them, and a second
// readout error on a qubit, instead.
TEST(NoiseModelJson, RepeatedKeysAndReadoutErrorsAreRefused) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"errors":[{"type":"qerror","operations":["x"],"channel":{"name":"bit_flip","p":0.5}}],"errors":[]})",
       "noise model 'm.json': (top level): key 'errors' is given twice"},
      {R"({"errors":[{"type":"qerror","operations":["x"],"channel":{"name":"bit_flip","p":0.5,"p":0.0}}]})",
       "noise model 'm.json': errors[0].channel: key 'p' is given twice"},
      {R"({"errors":[{"type":"qerror","operations":["x"],"channel":{"name":"bit_flip","p":0.1}},
                     {"type":"qerror","operations":["x"],"type":"roerror","channel":{"name":"bit_flip","p":0.1}}]})",
       "noise model 'm.json': errors[1]: key 'type' is given twice"},
      {R"({"errors":[{"type":"roerror","operations":["measure"],"probabilities":[[1,0],[0.3,0.7]]},
                     {"type":"roerror","operations":["measure"],"probabilities":[[1,0],[1,0]]}]})",
       "noise model 'm.json': errors[1]: is a second readout error on every qubit (errors[0] is one already)"},
      {R"({"errors":[{"type":"roerror","operations":["measure"],"probabilities":[[1,0],[0.3,0.7]],"gate_qubits":[[0],[2]]},
                     {"type":"roerror","operations":["measure"],"probabilities":[[1,0],[1,0]],"gate_qubits":[[2]]}]})",
       "noise model 'm.json': errors[1].gate_qubits[0]: is qubit 2, which has a readout error already (errors[0])"},
      {R"({"errors":[{"type":"qerror","operations":["x"],"channel":{"name":"bit_flip","p":1e999}}]})",
       "noise model 'm.json': errors[0].channel.p: number overflow parsing '1e999'; numbers must fit in a double"},
      {R"({"errors":[{"type":"qerror","operations":["x"],"operators":[[[1,0],[0,-1e400]]]}]})",
       "noise model 'm.json': errors[0].operators[0][1][1]: number overflow"},
  };
  for (const auto& [text, wanted] : bad) {
    const std::string m = message_of(text);
    EXPECT_NE(m.find(wanted), std::string::npos) << "model: " << text << "\ngot: " << m << "\nwanted: " << wanted;
  }
  // Equal keys in different objects are fine; a readout error on every qubit and one naming a
  // qubit may go together, the one naming the qubit wins (Qiskit's rule) in either order.
  for (const bool all_first : {true, false}) {
    const std::string all = R"({"type":"roerror","operations":["measure"],"probabilities":[[0.9,0.1],[0.1,0.9]]})";
    const std::string one = R"({"type":"roerror","operations":["measure"],"probabilities":[[0.8,0.2],[0.2,0.8]],"gate_qubits":[[1]]})";
    const NoiseModel m = read_noise_model("{\"errors\":[" + (all_first ? all + "," + one : one + "," + all) + "]}", "m.json");
    ASSERT_TRUE(m.readout(0) && m.readout(1));
    EXPECT_DOUBLE_EQ(m.readout(0)->p[0][1], 0.1);
    EXPECT_DOUBLE_EQ(m.readout(1)->p[0][1], 0.2);
  }
}

}  // namespace
}  // namespace qlasim::noise
