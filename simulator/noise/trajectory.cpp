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

}  // namespace

NoisyCircuit::NoisyCircuit(const Circuit& circuit, const NoiseModel& model)
    : circuit_(model.prepare(circuit)), readout_(static_cast<std::size_t>(circuit_.num_qubits())) {
  const auto& ops = circuit_.ops();
  steps_.resize(ops.size());
  for (std::size_t i = 0; i < ops.size(); ++i) {
    if (ops[i].kind == GateKind::Measure) measures_ = true;
    for (const Placement& p : model.after(ops[i])) {
      Step s{p.channel, p.qubits, {}};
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

void NoisyCircuit::run_trajectory(StateVector& state, Rng& rng, std::vector<std::uint8_t>& clbits, const Executor& exec,
                                  std::size_t begin, std::size_t end) const {
  const auto& ops = circuit_.ops();
  for (std::size_t i = begin; i < end; ++i) {
    const Gate& g = ops[i];
    if (!condition_holds(g, clbits)) continue;
    if (g.kind == GateKind::Measure) {
      for (std::size_t k = 0; k < g.targets.size(); ++k) {
        const bool v = measure(state, g.targets[k], rng, exec.parallel());
        clbits[static_cast<std::size_t>(g.clbits[k])] = read(g.targets[k], v, rng) ? 1 : 0;
      }
      continue;
    }
    if (g.kind == GateKind::Reset) {
      for (Qubit q : g.targets) reset(state, q, rng, exec.parallel());
      continue;
    }
    exec.apply(state, g);
    for (const Step& s : steps_[i]) apply_sampled(state, s, rng, exec);
  }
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

void apply_sampled(StateVector& state, const NoisyCircuit::Step& s, Rng& rng, const Executor& exec) {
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
    for (const Gate& g : s.terms[pick]) exec.apply(state, g);
    return;
  }
  // p_i = tr(K_i rho_Q K_i^dagger) on the channel's qubits; the state's norm is 1.
  const Eigen::MatrixXcd rho = reduced_density(state, s.qubits);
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
  const Eigen::Matrix<Amp, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m = ops[pick] / std::sqrt(p[pick] / total);
  if (s.qubits.size() == 1) {
    kernels::apply_1q(state.data(), state.num_qubits(), s.qubits[0], m.data(), {}, exec.parallel());
  } else {
    kernels::apply_dense(state.data(), state.num_qubits(), s.qubits, m.data(), {}, exec.parallel());
  }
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

NoisyRunResult run_noisy(const Circuit& circuit, const NoiseModel& model, Method method, std::uint64_t shots,
                         bool want_probabilities, Rng& rng, std::uint64_t trajectories, const Parallel& parallel) {
  const NoisyCircuit nc(circuit, model);
  const Circuit& c = nc.circuit();
  const int n = c.num_qubits();
  NoisyRunResult res;
  res.method = resolve_method(c, method);
  if (shots > kMaxShots) throw ResourceLimit("run: " + std::to_string(shots) + " shots, allowed at most 2^30");
  std::vector<std::pair<Qubit, int>> finals;  // the final measurements: qubit -> clbit
  for (std::size_t i = nc.final_start(); i < c.size(); ++i)
    if (c.ops()[i].kind == GateKind::Measure)
      for (std::size_t k = 0; k < c.ops()[i].targets.size(); ++k) finals.emplace_back(c.ops()[i].targets[k], c.ops()[i].clbits[k]);
  std::vector<std::uint8_t> bits(static_cast<std::size_t>(c.num_clbits()));
  // The key of one outcome given the basis index of the state the final measurements read.
  auto key_of = [&](std::uint64_t index) {
    if (!nc.measures()) {
      std::uint64_t read = 0;
      for (Qubit q = 0; q < n; ++q)
        if (nc.read(q, (index >> q) & 1U, rng)) read |= std::uint64_t{1} << q;
      return bitstring(read, n);
    }
    for (const auto& [q, b] : finals) bits[static_cast<std::size_t>(b)] = nc.read(q, (index >> q) & 1U, rng) ? 1 : 0;
    return clbit_string(bits);
  };

  if (res.method == Method::DensityMatrix) {
    if (nc.dynamic())
      throw InvalidArgument("run: the density matrix does not run mid-circuit measurement or classically conditioned "
                            "gates; use --method statevector (or auto)");
    DensityMatrix rho(n, parallel);
    nc.run_density(rho);
    std::vector<double> p = rho.probabilities();
    if (shots > 0) {
      std::vector<double> cdf(p.size());
      double total = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i) cdf[i] = (total += p[i]);
      for (std::uint64_t s = 0; s < shots; ++s) {
        const double u = uniform01(rng) * total;
        auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
        if (it == cdf.end()) --it;
        std::fill(bits.begin(), bits.end(), 0);
        ++res.counts[key_of(static_cast<std::uint64_t>(it - cdf.begin()))];
      }
    }
    if (want_probabilities) res.probabilities = std::move(p);
    return res;
  }

  const Executor exec(parallel);
  const std::uint64_t runs = shots > 0 ? shots : trajectories;
  res.trajectories = runs;
  StateVector st(n, parallel);
  std::vector<double> sum;
  if (want_probabilities) sum.assign(st.size(), 0.0);
  for (std::uint64_t r = 0; r < runs; ++r) {
    st.set_basis_state(0);
    std::fill(bits.begin(), bits.end(), 0);
    nc.run_trajectory(st, rng, bits, exec, 0, nc.final_start());
    if (want_probabilities)
      for (std::uint64_t i = 0; i < st.size(); ++i) sum[i] += std::norm(st[i]);
    if (shots == 0) continue;
    if (nc.measures()) {
      nc.run_trajectory(st, rng, bits, exec, nc.final_start(), c.size());
      ++res.counts[clbit_string(bits)];
    } else {
      ++res.counts[key_of(sample(st, 1, rng).front())];
    }
  }
  if (want_probabilities) {
    for (double& x : sum) x /= static_cast<double>(runs);
    res.probabilities = std::move(sum);
  }
  return res;
}

}  // namespace qlasim::noise
