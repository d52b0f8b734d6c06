#include "simulator/noise/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "circuit/error.hpp"
#include "simulator/classical.hpp"
#include "simulator/kernels.hpp"
#include "simulator/measure.hpp"

namespace qlasim::noise {
namespace {

// Gate g of a channel's term, moved from local qubits onto `qubits`.
Gate placed(Gate g, const std::vector<Qubit>& qubits) {
  for (Qubit& q : g.targets) q = qubits[static_cast<std::size_t>(q)];
  for (Control& c : g.controls) c.qubit = qubits[static_cast<std::size_t>(c.qubit)];
  return g;
}

// Bit t set if some K_i^dagger K_i of a Kraus channel has an entry between basis states that
// differ on the channel's qubit t: the norms read rho's coherences there.
unsigned coherences(const Channel& ch) {
  unsigned mask = 0;
  if (ch.is_mixture()) return mask;
  for (const Eigen::MatrixXcd& k : ch.operators()) {
    const Eigen::MatrixXcd m = k.adjoint() * k;
    for (Eigen::Index j = 0; j < m.rows(); ++j)
      for (Eigen::Index l = 0; l < m.cols(); ++l)
        if (m(j, l) != Amp(0.0)) mask |= static_cast<unsigned>(j ^ l);
  }
  return mask;
}

}  // namespace

NoisyCircuit::NoisyCircuit(const Circuit& circuit, const NoiseModel& model)
    : circuit_(model.prepare(circuit)), readout_(static_cast<std::size_t>(circuit_.num_qubits())) {
  const auto& ops = circuit_.ops();
  steps_.resize(ops.size());
  for (std::size_t i = 0; i < ops.size(); ++i) {
    if (ops[i].kind == GateKind::Measure) measures_ = true;
    for (const Placement& p : model.after(ops[i])) {
      Step s{p.channel, p.qubits, {}, coherences(*p.channel)};
      for (const Circuit& term : p.channel->unitaries()) {
        std::vector<Gate> gs;
        for (const Gate& g : term.ops()) gs.push_back(placed(g, p.qubits));
        s.terms.push_back(std::move(gs));
      }
      steps_[i].push_back(std::move(s));
    }
  }
  for (Qubit q = 0; q < circuit_.num_qubits(); ++q) readout_[static_cast<std::size_t>(q)] = model.readout(q);
  final_start_ = ops.size();
  while (final_start_ > 0) {
    const Gate& g = ops[final_start_ - 1];
    if (g.condition || (g.kind != GateKind::Measure && g.kind != GateKind::Barrier)) break;
    --final_start_;
  }
  for (std::size_t i = 0; i < final_start_; ++i)
    if (ops[i].kind == GateKind::Measure || ops[i].condition) dynamic_ = true;
}

bool NoisyCircuit::read(Qubit q, bool value, Rng& rng) const {
  const auto& r = readout_[static_cast<std::size_t>(q)];
  if (!r) return value;
  const double flip = r->p[value ? 1 : 0][value ? 0 : 1];
  return uniform01(rng) < flip ? !value : value;
}

void NoisyCircuit::run_trajectory(TrajectoryState& state, Rng& rng, std::vector<std::uint8_t>& clbits,
                                  std::size_t begin, std::size_t end) const {
  const std::span<const Gate> ops(circuit_.ops());
  for (std::size_t i = begin; i < end; ++i) {
    const Gate& g = ops[i];
    if (!condition_holds(g, clbits)) continue;
    if (g.kind == GateKind::Measure) {
      for (std::size_t k = 0; k < g.targets.size(); ++k) {
        const bool v = state.measure(g.targets[k], rng);
        clbits[static_cast<std::size_t>(g.clbits[k])] = read(g.targets[k], v, rng) ? 1 : 0;
      }
      continue;
    }
    if (g.kind == GateKind::Reset) {
      for (Qubit q : g.targets) state.reset(q, rng);
      continue;
    }
    const std::span<const Gate> ahead = ops.subspan(i + 1);
    state.apply(g, ahead);
    for (const Step& s : steps_[i]) apply_sampled(state, s, rng, ahead);
  }
}

void NoisyCircuit::run_trajectory(StateVector& state, Rng& rng, std::vector<std::uint8_t>& clbits, const Executor& exec,
                                  std::size_t begin, std::size_t end) const {
  StateVectorTrajectory whole(state, exec);
  run_trajectory(whole, rng, clbits, begin, end);
}

void NoisyCircuit::run_density(DensityMatrix& rho) const {
  const auto& ops = circuit_.ops();
  for (std::size_t i = 0; i < final_start_; ++i) {
    const Gate& g = ops[i];
    if (g.condition || g.kind == GateKind::Measure)
      throw InvalidArgument("density matrix: mid-circuit measurement and classically conditioned gates are not "
                            "supported ('" + g.name() + "'); use --method statevector");
    if (g.kind == GateKind::Reset) {
      for (Qubit q : g.targets) rho.reset(q);
      continue;
    }
    rho.apply(g);
    for (const Step& s : steps_[i]) rho.apply(*s.channel, s.qubits);
  }
}

Eigen::MatrixXcd reduced_density(const StateVector& state, std::span<const Qubit> qubits) {
  const int k = static_cast<int>(qubits.size());
  const int n = state.num_qubits();
  const std::size_t d = std::size_t{1} << k;
  std::uint64_t mask = 0, off[4] = {0, 0, 0, 0};
  for (int t = 0; t < k; ++t) mask |= std::uint64_t{1} << qubits[static_cast<std::size_t>(t)];
  for (std::size_t j = 0; j < d; ++j)
    for (int t = 0; t < k; ++t)
      if ((j >> t) & 1U) off[j] |= std::uint64_t{1} << qubits[static_cast<std::size_t>(t)];
  const kernels::BitPositions pos = kernels::BitPositions::from_mask(mask);
  Amp acc[4][4] = {};
  const Amp* a = state.data();
  const std::uint64_t groups = std::uint64_t{1} << (n - k);
  for (std::uint64_t i = 0; i < groups; ++i) {
    const std::uint64_t base = pos.insert_zeros(i);
    Amp v[4];
    for (std::size_t j = 0; j < d; ++j) v[j] = a[base | off[j]];
    for (std::size_t j = 0; j < d; ++j)
      for (std::size_t l = 0; l < d; ++l) acc[j][l] += v[j] * std::conj(v[l]);
  }
  Eigen::MatrixXcd rho(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(d));
  for (std::size_t j = 0; j < d; ++j)
    for (std::size_t l = 0; l < d; ++l) rho(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(l)) = acc[j][l];
  return rho;
}

void apply_sampled(TrajectoryState& state, const NoisyCircuit::Step& s, Rng& rng, std::span<const Gate> ahead) {
  const Channel& ch = *s.channel;
  const double u = uniform01(rng);
  if (ch.is_mixture()) {
    const auto& p = ch.probabilities();
    std::size_t pick = p.size() - 1;
    double cumulative = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      cumulative += p[i];
      if (u < cumulative) {
        pick = i;
        break;
      }
    }
    for (const Gate& g : s.terms[pick]) state.apply(g, ahead);
    return;
  }
  // p_i = tr(K_i rho_Q K_i^dagger) on the channel's qubits; the state's norm is 1.
  const Eigen::MatrixXcd rho = state.reduced_density(s.qubits, s.coherences, ahead);
  const auto& ops = ch.operators();
  std::size_t pick = ops.size();
  double total = 0.0, cumulative = 0.0;
  std::vector<double> p(ops.size());
  for (std::size_t i = 0; i < ops.size(); ++i) {
    p[i] = std::max(0.0, (ops[i] * rho * ops[i].adjoint()).trace().real());
    total += p[i];
  }
  for (std::size_t i = 0; i < ops.size(); ++i) {
    cumulative += p[i];
    if (p[i] > 0.0 && u * total < cumulative) {
      pick = i;
      break;
    }
  }
  if (pick == ops.size())  // rounding pushed u past the end: the last operator that can happen
    for (std::size_t i = 0; i < ops.size(); ++i)
      if (p[i] > 0.0) pick = i;
  state.apply_matrix(s.qubits, ops[pick] / std::sqrt(p[pick] / total), ahead);
}

bool StateVectorTrajectory::measure(Qubit q, Rng& rng) { return qlasim::measure(state_, q, rng, exec_.parallel()); }

void StateVectorTrajectory::reset(Qubit q, Rng& rng) { qlasim::reset(state_, q, rng, exec_.parallel()); }

Eigen::MatrixXcd StateVectorTrajectory::reduced_density(const std::vector<Qubit>& qubits, unsigned,
                                                        std::span<const Gate>) {
  return noise::reduced_density(state_, qubits);
}

void StateVectorTrajectory::apply_matrix(const std::vector<Qubit>& qubits, const Eigen::MatrixXcd& matrix,
                                         std::span<const Gate>) {
  const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m = matrix;
  if (qubits.size() == 1) {
    kernels::apply_1q(state_.data(), state_.num_qubits(), qubits[0], m.data(), {}, exec_.parallel());
  } else {
    kernels::apply_dense(state_.data(), state_.num_qubits(), qubits, m.data(), {}, exec_.parallel());
  }
}

std::uint64_t StateVectorTrajectory::sample_one(Rng& rng) { return sample(state_, 1, rng).front(); }

void StateVectorTrajectory::add_probabilities(std::vector<double>& sum) {
  for (std::uint64_t i = 0; i < state_.size(); ++i) sum[i] += std::norm(state_[i]);
}

Method resolve_method(const Circuit& circuit, Method method) {
  if (method != Method::Auto) return method;
  if (circuit.num_qubits() > kAutoDensityQubits) return Method::StateVector;
  for (std::size_t i = 0; i + 1 < circuit.size(); ++i) {
    const Gate& g = circuit.ops()[i];
    if (g.condition) return Method::StateVector;
  }
  // mid-circuit measurement: a measure followed by anything but measures and barriers
  bool seen_measure = false;
  for (const Gate& g : circuit.ops()) {
    if (g.kind == GateKind::Measure) seen_measure = true;
    else if (seen_measure && g.kind != GateKind::Barrier) return Method::StateVector;
  }
  return Method::DensityMatrix;
}

namespace {

// The keys of `qlasim run`: the classical bits c[m-1]..c[0] if the circuit measures, else the
// qubits q[n-1]..q[0], each read through its readout error.
class Keys {
 public:
  explicit Keys(const NoisyCircuit& nc) : nc_(nc), bits_(static_cast<std::size_t>(nc.circuit().num_clbits())) {
    const Circuit& c = nc.circuit();
    for (std::size_t i = nc.final_start(); i < c.size(); ++i)
      if (c.ops()[i].kind == GateKind::Measure)
        for (std::size_t k = 0; k < c.ops()[i].targets.size(); ++k)
          finals_.emplace_back(c.ops()[i].targets[k], c.ops()[i].clbits[k]);
  }
  // The key of one outcome given the basis index of the state the final measurements read.
  std::string of(std::uint64_t index, Rng& rng) {
    const int n = nc_.circuit().num_qubits();
    if (!nc_.measures()) {
      std::uint64_t read = 0;
      for (Qubit q = 0; q < n; ++q)
        if (nc_.read(q, (index >> q) & 1U, rng)) read |= std::uint64_t{1} << q;
      return bitstring(read, n);
    }
    std::fill(bits_.begin(), bits_.end(), 0);
    for (const auto& [q, b] : finals_) bits_[static_cast<std::size_t>(b)] = nc_.read(q, (index >> q) & 1U, rng) ? 1 : 0;
    return clbit_string(bits_);
  }

 private:
  const NoisyCircuit& nc_;
  std::vector<std::pair<Qubit, int>> finals_;  // the final measurements: qubit -> clbit
  std::vector<std::uint8_t> bits_;
};

void check_shots(std::uint64_t shots) {
  if (shots > kMaxShots) throw ResourceLimit("run: " + std::to_string(shots) + " shots, allowed at most 2^30");
}

}  // namespace

NoisyRunResult run_trajectories(const NoisyCircuit& nc, TrajectoryState& st, std::uint64_t shots,
                                bool want_probabilities, Rng& rng, std::uint64_t trajectories) {
  check_shots(shots);
  const Circuit& c = nc.circuit();
  NoisyRunResult res;
  res.method = Method::StateVector;
  Keys keys(nc);
  const std::uint64_t runs = shots > 0 ? shots : trajectories;
  res.trajectories = runs;
  std::vector<std::uint8_t> bits(static_cast<std::size_t>(c.num_clbits()));
  std::vector<double> sum;
  if (want_probabilities) sum.assign(std::size_t{1} << c.num_qubits(), 0.0);
  for (std::uint64_t r = 0; r < runs; ++r) {
    st.set_zero();
    std::fill(bits.begin(), bits.end(), 0);
    nc.run_trajectory(st, rng, bits, 0, nc.final_start());
    if (want_probabilities) st.add_probabilities(sum);
    if (shots == 0) continue;
    if (nc.measures()) {
      nc.run_trajectory(st, rng, bits, nc.final_start(), c.size());
      add_count(res.counts, clbit_string(bits), shots);
    } else {
      add_count(res.counts, keys.of(st.sample_one(rng), rng), shots);
    }
  }
  if (want_probabilities) {
    for (double& x : sum) x /= static_cast<double>(runs);
    res.probabilities = std::move(sum);
  }
  return res;
}

NoisyRunResult run_noisy(const Circuit& circuit, const NoiseModel& model, Method method, std::uint64_t shots,
                         bool want_probabilities, Rng& rng, std::uint64_t trajectories, const Parallel& parallel) {
  const NoisyCircuit nc(circuit, model);
  const Circuit& c = nc.circuit();
  const int n = c.num_qubits();
  check_shots(shots);
  if (resolve_method(c, method) == Method::StateVector) {
    const Executor exec(parallel);
    StateVector st(n, parallel);
    StateVectorTrajectory whole(st, exec);
    return run_trajectories(nc, whole, shots, want_probabilities, rng, trajectories);
  }
  if (nc.dynamic())
    throw InvalidArgument("run: the density matrix does not run mid-circuit measurement or classically conditioned "
                          "gates; use --method statevector (or auto)");
  NoisyRunResult res;
  res.method = Method::DensityMatrix;
  DensityMatrix rho(n, parallel);
  nc.run_density(rho);
  std::vector<double> p = rho.probabilities();
  if (shots > 0) {
    Keys keys(nc);
    std::vector<double> cdf(p.size());
    double total = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) cdf[i] = (total += p[i]);
    for (std::uint64_t s = 0; s < shots; ++s) {
      const double u = uniform01(rng) * total;
      auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
      if (it == cdf.end()) --it;
      add_count(res.counts, keys.of(static_cast<std::uint64_t>(it - cdf.begin()), rng), shots);
    }
  }
  if (want_probabilities) res.probabilities = std::move(p);
  return res;
}

}  // namespace qlasim::noise
