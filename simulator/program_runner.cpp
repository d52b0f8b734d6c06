#include "simulator/program_runner.hpp"

#include <cmath>
#include <cstring>

#include "simulator/measure.hpp"

namespace qlasim {

void StateMachine::restart() {
  used_ = 0;
  pending_.clear();
  pending_phase_ = 0.0;
  state_.set_basis_state(0);
}

std::uint64_t StateMachine::sample_one() {
  flush();
  return sample(state_, 1, rng_).front();
}

void StateMachine::add_qubits(int count) {
  flush();
  const int want = used_ + count;
  if (want > state_.num_qubits()) {
    // The new qubits are the high bits, in |0>: the old amplitudes keep their indices.
    StateVector bigger(want);
    for (std::uint64_t i = 0; i < state_.size(); ++i) bigger[i] = state_[i];
    state_ = std::move(bigger);
  }
  used_ = want;
}

void StateMachine::apply(const Gate& gate) {
  if (!options_.plans) return executor_.apply(state_, gate);
  pending_.push_back(gate);
}

// One pass for both outcome probabilities, one to project (qlasim::measure takes three): the same
// draw, outcome 1 when uniform01 * (p0 + p1) < p1.
bool StateMachine::measure(Qubit qubit) {
  flush();
  const auto [p0, p1] = outcome_probabilities(state_, qubit, executor_.parallel());
  const bool one = uniform01(rng_) * (p0 + p1) < p1;
  collapse(state_, qubit, one, one ? p1 : p0, executor_.parallel());
  return one;
}

void StateMachine::measure_all(const std::vector<Qubit>& qubits, std::vector<std::uint8_t>& outcomes) {
  flush();
  if (qubits.size() < 3) {  // one by one is as cheap
    outcomes.clear();
    for (Qubit q : qubits) outcomes.push_back(measure(q) ? 1 : 0);
    return;
  }
  outcomes = measure_qubits(state_, qubits, rng_, executor_.parallel());
}

void StateMachine::reset(Qubit qubit) {
  flush();
  const auto [p0, p1] = outcome_probabilities(state_, qubit, executor_.parallel());
  const bool one = uniform01(rng_) * (p0 + p1) < p1;
  collapse_to_zero(state_, qubit, one, one ? p1 : p0, executor_.parallel());
}

void StateMachine::global_phase(double angle) {
  if (options_.plans) {
    pending_phase_ = add_angles(pending_phase_, angle);  // modulo 2 pi once large: never overflows
    return;
  }
  const Amp f = std::polar(1.0, angle);
  for (auto& a : state_.amplitudes()) a *= f;
}

void StateMachine::apply_directly() {
  for (const Gate& g : pending_) executor_.apply(state_, g);
  if (pending_phase_ != 0.0) {
    const Amp f = std::polar(1.0, pending_phase_);
    for (auto& a : state_.amplitudes()) a *= f;
  }
}

namespace {

std::uint64_t bits_of(double x) {
  std::uint64_t u = 0;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {
  h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  return h;
}

// A hash of what Gate::operator== compares (a dense matrix only by its size).
std::uint64_t stretch_hash(const std::vector<Gate>& gates, double phase, int n) {
  std::uint64_t h = mix(static_cast<std::uint64_t>(n), bits_of(phase));
  for (const Gate& g : gates) {
    h = mix(h, static_cast<std::uint64_t>(g.kind));
    for (Qubit t : g.targets) h = mix(h, static_cast<std::uint64_t>(t));
    for (const Control& c : g.controls) h = mix(h, (static_cast<std::uint64_t>(c.qubit) << 1) | (c.value ? 1U : 0U));
    for (double p : g.params) h = mix(h, bits_of(p));
    if (g.matrix) h = mix(h, static_cast<std::uint64_t>(g.matrix->size()));
  }
  return h;
}

}  // namespace

void StateMachine::flush() {
  if (pending_.empty() && pending_phase_ == 0.0) return;
  const int n = state_.num_qubits();
  if (n < options_.min_plan_qubits || pending_.size() < options_.min_plan_gates) {
    apply_directly();
  } else {
    const std::uint64_t h = stretch_hash(pending_, pending_phase_, n);
    std::vector<Stretch>& bucket = stretches_[h];
    Stretch* seen = nullptr;
    for (Stretch& s : bucket)
      if (s.num_qubits == n && s.phase == pending_phase_ && s.gates == pending_) seen = &s;
    if (seen && !seen->plan) {
      Circuit c(n);
      c.reserve(pending_.size());
      for (const Gate& g : pending_) c.append(g);
      c.add_global_phase(pending_phase_);
      seen->plan = std::make_unique<Plan>(c, n, options_.plan);
      ++plans_built_;
    }
    if (seen) {
      executor_.run(*seen->plan, state_);
      ++planned_runs_;
    } else {
      apply_directly();
      if (num_stretches_ < options_.max_cached) {
        bucket.push_back({pending_, pending_phase_, n, nullptr});
        ++num_stretches_;
      }
    }
  }
  pending_.clear();
  pending_phase_ = 0.0;
}

namespace {

// One shot. An error found while running it (a division by zero, an index out of range, a loop
// over its limit: values measured in this shot decide) ends the whole run, once, with the shot
// named: the same type, the same position, " (in shot k of n ...)" after the message.
void run_one_shot(const qasm::Program& program, qasm::Machine& m, std::vector<std::uint8_t>& bits, std::uint64_t shot,
                  std::uint64_t shots) {
  const std::string where = " (in shot " + std::to_string(shot + 1) + " of " + std::to_string(shots) +
                            (shot == 0 ? ")" : ", after " + std::to_string(shot) + " shot" + (shot == 1 ? "" : "s") +
                                                   " without error)");
  try {
    program.run_shot(m, bits);
  } catch (const ParseError& e) {
    const ParseError& first = [&]() -> const ParseError& {
      const auto* all = dynamic_cast<const qasm::ParseErrors*>(&e);
      return all && !all->errors().empty() ? all->errors().front() : e;
    }();
    std::string message = first.what();
    const std::string prefix =
        first.file() + ":" + std::to_string(first.line()) + ":" + std::to_string(first.column()) + ": ";
    if (message.compare(0, prefix.size(), prefix) == 0) message.erase(0, prefix.size());
    throw qasm::ParseErrors({ParseError(first.file(), first.line(), first.column(), message + where)});
  } catch (const ResourceLimit& e) {
    throw ResourceLimit(e.what() + where);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(e.what() + where);
  }
}

// Passes everything on to a machine and notes whether the shot measured.
class MeasureWatch final : public qasm::Machine {
 public:
  explicit MeasureWatch(ShotMachine& m) : m_(m) {}
  void add_qubits(int count) override { m_.add_qubits(count); }
  void apply(const Gate& gate) override { m_.apply(gate); }
  bool measure(Qubit qubit) override {
    measured = true;
    return m_.measure(qubit);
  }
  void measure_all(const std::vector<Qubit>& qubits, std::vector<std::uint8_t>& outcomes) override {
    measured = true;
    m_.measure_all(qubits, outcomes);
  }
  void reset(Qubit qubit) override { m_.reset(qubit); }
  void global_phase(double angle) override { m_.global_phase(angle); }
  bool measured = false;

 private:
  ShotMachine& m_;
};

}  // namespace

std::map<std::string, std::uint64_t> run_program_shots(const qasm::Program& program, std::uint64_t shots, Rng& rng,
                                                       int* num_qubits, int* num_clbits, const StateMachineOptions& options,
                                                       bool* by_bits) {
  StateMachine m(rng, Executor(), options);
  return run_program_shots(program, shots, m, num_qubits, num_clbits, by_bits);
}

std::map<std::string, std::uint64_t> run_program_shots(const qasm::Program& program, std::uint64_t shots,
                                                       ShotMachine& m, int* num_qubits, int* num_clbits, bool* by_bits) {
  std::map<std::string, std::uint64_t> counts;
  std::vector<std::uint8_t> bits;
  for (std::uint64_t shot = 0; shot < shots; ++shot) {
    m.restart();
    MeasureWatch watch(m);
    run_one_shot(program, watch, bits, shot, shots);
    std::string key;
    // Keyed by the bits when the shot measured, as run_circuit keys a circuit that measures; the
    // values bits were given (bit[2] o = "01") do not decide it.
    const bool keyed_by_bits = watch.measured && !bits.empty();
    if (by_bits) *by_bits = keyed_by_bits;
    if (keyed_by_bits) {
      key.assign(bits.size(), '0');
      for (std::size_t i = 0; i < bits.size(); ++i)
        if (bits[i]) key[bits.size() - 1 - i] = '1';
    } else {
      const std::uint64_t idx = m.sample_one();
      key.assign(static_cast<std::size_t>(m.num_qubits()), '0');
      for (int i = 0; i < m.num_qubits(); ++i)
        if ((idx >> i) & 1U) key[static_cast<std::size_t>(m.num_qubits() - 1 - i)] = '1';
    }
    add_count(counts, std::move(key), shots);
    if (num_qubits) *num_qubits = m.num_qubits();
    if (num_clbits) *num_clbits = static_cast<int>(bits.size());
  }
  return counts;
}

}  // namespace qlasim
