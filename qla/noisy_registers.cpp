#include "qla/noisy_registers.hpp"

#include <algorithm>
#include <string>

#include "circuit/error.hpp"
#include "qla/checkpoint.hpp"
#include "simulator/noise/trajectory.hpp"

namespace qlasim::qla {

std::uint64_t noise_model_hash(const noise::NoiseModel& model) {
  StateWriter w;
  w.str(basis_name(model.basis()));
  auto qubits = [&w](const std::vector<Qubit>& qs) {
    w.u64(qs.size());
    for (const Qubit q : qs) w.i64(q);
  };
  w.u64(model.errors().size());
  for (const noise::QuantumError& e : model.errors()) {
    w.u64(e.operations.size());
    for (const std::string& op : e.operations) w.str(op);
    w.u64(e.gate_qubits.size());
    for (const auto& qs : e.gate_qubits) qubits(qs);
    w.u64(e.channel.operators().size());
    for (const Eigen::MatrixXcd& k : e.channel.operators()) {
      w.u64(static_cast<std::uint64_t>(k.rows()));
      for (Eigen::Index i = 0; i < k.size(); ++i) {
        w.f64(k.data()[i].real());
        w.f64(k.data()[i].imag());
      }
    }
  }
  w.u64(model.readout_errors().size());
  for (const noise::ReadoutAttachment& r : model.readout_errors()) {
    qubits(r.qubits);
    for (const auto& row : r.error.p)
      for (const double p : row) w.f64(p);
  }
  return fnv1a64(w.bytes());
}
NoisyRegisters::NoisyRegisters(std::shared_ptr<const noise::NoiseModel> model, int num_states, int num_qubits,
                               const Circuit& prep)
    : model_(model ? std::move(model) : throw InvalidArgument("NoisyRegisters: no noise model")),
      num_qubits_(num_qubits),
      dim_(std::size_t{1} << num_qubits),
      prep_(prep, *model_) {
  noise::DensityMatrix start(num_qubits, Parallel::serial());
  prep_.run_density(start);
  const std::size_t d2 = dim_ * dim_;
  start_.assign(start.vector().data(), start.vector().data() + d2);
  rho_.resize(static_cast<std::size_t>(num_states) * d2);
  for (int s = 0; s < num_states; ++s) reprepare(s);
}

void NoisyRegisters::reprepare(int s) noexcept {
  std::copy(start_.begin(), start_.end(), rho_.begin() + static_cast<std::ptrdiff_t>(s) * static_cast<std::ptrdiff_t>(start_.size()));
}

void NoisyRegisters::add_update(std::uint32_t id, const Circuit& update) {
  if (id != updates_.size()) throw InvalidArgument("NoisyRegisters: update ids must come in order");
  const std::size_t d2 = dim_ * dim_;
  noise::NoisyCircuit nc(update, *model_);
  std::vector<Amp> t(d2 * d2);
  noise::DensityMatrix e(num_qubits_, Parallel::serial());
  for (std::size_t j = 0; j < d2; ++j) {  // column j: the noisy update of the basis matrix E_j
    for (std::size_t i = 0; i < d2; ++i) e.vector()[i] = i == j ? 1.0 : 0.0;
    nc.run_density(e);
    for (std::size_t i = 0; i < d2; ++i) t[i * d2 + j] = e.vector()[i];
  }
  updates_.push_back(std::move(nc));
  transfer_.push_back(std::move(t));
}

void NoisyRegisters::apply(int s, std::uint32_t id) noexcept {
  const std::size_t d2 = dim_ * dim_;
  Amp* r = rho_.data() + static_cast<std::size_t>(s) * d2;
  const Amp* t = transfer_[id].data();
  Amp in[64];
  for (std::size_t i = 0; i < d2; ++i) in[i] = r[i];
  for (std::size_t i = 0; i < d2; ++i) {
    double re = 0.0, im = 0.0;
    const Amp* row = t + i * d2;
    for (std::size_t j = 0; j < d2; ++j) {
      re += row[j].real() * in[j].real() - row[j].imag() * in[j].imag();
      im += row[j].real() * in[j].imag() + row[j].imag() * in[j].real();
    }
    r[i] = Amp(re, im);
  }
}

int NoisyRegisters::sample_from(const double* diag, int num_actions, Rng& rng) const {
  for (;;) {
    // the true outcome, then each bit as its readout error reads it
    double total = 0.0;
    for (std::size_t a = 0; a < dim_; ++a) total += diag[a];
    const double u = uniform01(rng) * total;
    double cumulative = 0.0;
    std::size_t outcome = dim_ - 1;
    for (std::size_t a = 0; a < dim_; ++a) {
      cumulative += diag[a];
      if (diag[a] > 0.0 && u < cumulative) {
        outcome = a;
        break;
      }
    }
    std::size_t read = 0;
    for (int q = 0; q < num_qubits_; ++q) {
      bool bit = (outcome >> q) & 1U;
      if (const auto e = model_->readout(q); e && uniform01(rng) < e->p[bit ? 1 : 0][bit ? 0 : 1]) bit = !bit;
      if (bit) read |= std::size_t{1} << q;
    }
    if (read < static_cast<std::size_t>(num_actions)) return static_cast<int>(read);
  }
}

int NoisyRegisters::sample(int s, int num_actions, Rng& rng) const {
  double diag[8];
  for (std::size_t a = 0; a < dim_; ++a) diag[a] = std::max(0.0, rho(s)[a * (dim_ + 1)].real());
  return sample_from(diag, num_actions, rng);
}

int NoisyRegisters::sample_rerun(const std::vector<std::uint32_t>& history, int num_actions, Rng& rng) const {
  noise::DensityMatrix r(num_qubits_, Parallel::serial());
  prep_.run_density(r);
  for (std::uint32_t id : history) updates_[id].run_density(r);
  const std::vector<double> p = r.probabilities();
  return sample_from(p.data(), num_actions, rng);
}

double NoisyRegisters::purity(int s) const noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i < dim_ * dim_; ++i) sum += std::norm(rho(s)[i]);
  return sum;
}

void NoisyRegisters::save_state(StateWriter& w) const {
  for (const Amp& a : rho_) {
    w.f64(a.real());
    w.f64(a.imag());
  }
}

void NoisyRegisters::load_state(StateReader& r) {
  for (Amp& a : rho_) {
    const double re = r.f64();
    const double im = r.f64();
    a = Amp(re, im);
  }
}

}  // namespace qlasim::qla
