#include "simulator/noise/channel.hpp"

#include <cmath>
#include <sstream>

#include "circuit/error.hpp"
#include "circuit/unitary.hpp"

namespace qlasim::noise {
namespace {

using Mat = Eigen::MatrixXcd;

std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

[[noreturn]] void refuse(const std::string& channel, const std::string& what) {
  throw InvalidArgument("channel '" + channel + "': " + what);
}

void check_probability(const std::string& channel, const char* param, double v) {
  if (!(v >= 0.0 && v <= 1.0)) refuse(channel, std::string(param) + " is " + show(v) + ", allowed [0, 1]");
}

// The Pauli string as a circuit on its qubits (highest qubit first in the text).
Circuit pauli_circuit(const std::string& word) {
  const int k = static_cast<int>(word.size());
  Circuit c(k);
  for (int i = 0; i < k; ++i) {
    const char letter = word[static_cast<std::size_t>(k - 1 - i)];
    if (letter == 'X') c.append(gates::x(i));
    if (letter == 'Y') c.append(gates::y(i));
    if (letter == 'Z') c.append(gates::z(i));
  }
  return c;
}

std::vector<std::string> pauli_words(int k) {
  std::vector<std::string> out = {""};
  for (int i = 0; i < k; ++i) {
    std::vector<std::string> next;
    for (const auto& w : out)
      for (char l : std::string("IXYZ")) next.push_back(w + l);
    out = next;
  }
  return out;
}

Channel pauli_mixture(std::string name, const std::map<std::string, double>& probs, int k) {
  std::vector<double> p;
  std::vector<Circuit> u;
  double rest = 1.0;
  for (const auto& [word, q] : probs) {
    rest -= q;
    if (word == std::string(static_cast<std::size_t>(k), 'I')) continue;
    p.push_back(q);
    u.push_back(pauli_circuit(word));
  }
  p.insert(p.begin(), rest < 0.0 && rest > -kKrausTolerance ? 0.0 : rest);
  u.insert(u.begin(), Circuit(k));
  return Channel::mixture(std::move(name), std::move(p), std::move(u));
}

}  // namespace

Channel Channel::kraus(std::string name, std::vector<Mat> operators) {
  Channel c;
  c.name_ = std::move(name);
  c.kraus_ = std::move(operators);
  c.check();
  return c;
}

Channel Channel::mixture(std::string name, std::vector<double> probabilities, std::vector<Circuit> unitaries) {
  if (probabilities.size() != unitaries.size() || probabilities.empty())
    refuse(name, "a mixture needs one probability per unitary, and at least one of each");
  const int k = unitaries.front().num_qubits();
  double total = 0.0;
  for (std::size_t i = 0; i < probabilities.size(); ++i) {
    check_probability(name, ("probability " + std::to_string(i)).c_str(), probabilities[i]);
    if (unitaries[i].num_qubits() != k)
      refuse(name, "term " + std::to_string(i) + " acts on " + std::to_string(unitaries[i].num_qubits()) +
                       " qubits, term 0 on " + std::to_string(k));
    if (!unitaries[i].is_unitary()) refuse(name, "term " + std::to_string(i) + " measures, resets or is conditioned");
    total += probabilities[i];
  }
  if (std::abs(total - 1.0) > kKrausTolerance)
    refuse(name, "the probabilities sum to " + show(total) + ", allowed 1 within 1e-10");
  Channel c;
  c.name_ = std::move(name);
  for (std::size_t i = 0; i < probabilities.size(); ++i) {
    if (probabilities[i] == 0.0) continue;  // never picked, no Kraus operator
    c.kraus_.push_back(std::sqrt(probabilities[i]) * to_unitary(unitaries[i]));
    c.probabilities_.push_back(probabilities[i]);
    c.unitaries_.push_back(std::move(unitaries[i]));
  }
  c.check();
  return c;
}

void Channel::check() {
  if (kraus_.empty()) refuse(name_, "has no Kraus operator");
  const Eigen::Index dim = kraus_.front().rows();
  if (dim != 2 && dim != 4)
    refuse(name_, "operators are " + std::to_string(dim) + "x" + std::to_string(kraus_.front().cols()) +
                      ", allowed 2x2 (1 qubit) or 4x4 (2 qubits)");
  num_qubits_ = dim == 2 ? 1 : 2;
  Mat sum = Mat::Zero(dim, dim);
  identity_ = true;
  for (std::size_t i = 0; i < kraus_.size(); ++i) {
    const Mat& k = kraus_[i];
    if (k.rows() != dim || k.cols() != dim)
      refuse(name_, "operator " + std::to_string(i) + " is " + std::to_string(k.rows()) + "x" +
                        std::to_string(k.cols()) + ", operator 0 is " + std::to_string(dim) + "x" + std::to_string(dim));
    if (!k.allFinite()) refuse(name_, "operator " + std::to_string(i) + " has a non-finite entry");
    sum += k.adjoint() * k;
    const cplx d = k(0, 0);
    if ((k - d * Mat::Identity(dim, dim)).cwiseAbs().maxCoeff() > 1e-15) identity_ = false;
  }
  const double err = (sum - Mat::Identity(dim, dim)).cwiseAbs().maxCoeff();
  if (!(err <= kKrausTolerance))
    refuse(name_, "sum of K^dagger K differs from I by " + show(err) + " (allowed 1e-10): the channel does not "
                  "preserve the trace");
}

Mat Channel::superoperator() const {
  const Eigen::Index d = kraus_.front().rows();
  Mat s = Mat::Zero(d * d, d * d);
  for (const Mat& k : kraus_)
    for (Eigen::Index c = 0; c < d; ++c)
      for (Eigen::Index cp = 0; cp < d; ++cp) {
        const cplx kc = std::conj(k(c, cp));
        if (kc == cplx(0)) continue;
        s.block(c * d, cp * d, d, d) += kc * k;
      }
  return s;
}

Mat Channel::apply(const Mat& rho) const {
  Mat out = Mat::Zero(rho.rows(), rho.cols());
  for (const Mat& k : kraus_) out += k * rho * k.adjoint();
  return out;
}

Channel depolarizing(double p, int num_qubits) {
  if (num_qubits != 1 && num_qubits != 2)
    refuse("depolarizing", "num_qubits is " + std::to_string(num_qubits) + ", allowed 1 or 2");
  check_probability("depolarizing", "p", p);
  std::map<std::string, double> probs;
  const std::vector<std::string> words = pauli_words(num_qubits);
  for (const auto& w : words)
    if (w != std::string(static_cast<std::size_t>(num_qubits), 'I')) probs[w] = p / static_cast<double>(words.size());
  return pauli_mixture("depolarizing", probs, num_qubits);
}

Channel amplitude_damping(double gamma) {
  check_probability("amplitude_damping", "gamma", gamma);
  Mat k0(2, 2), k1(2, 2);
  k0 << 1, 0, 0, std::sqrt(1.0 - gamma);
  k1 << 0, std::sqrt(gamma), 0, 0;
  return Channel::kraus("amplitude_damping", {k0, k1});
}

Channel phase_damping(double lambda) {
  check_probability("phase_damping", "lambda", lambda);
  Mat k0(2, 2), k1(2, 2);
  k0 << 1, 0, 0, std::sqrt(1.0 - lambda);
  k1 << 0, 0, 0, std::sqrt(lambda);
  return Channel::kraus("phase_damping", {k0, k1});
}

Channel bit_flip(double p) {
  check_probability("bit_flip", "p", p);
  return pauli_mixture("bit_flip", {{"X", p}}, 1);
}

Channel phase_flip(double p) {
  check_probability("phase_flip", "p", p);
  return pauli_mixture("phase_flip", {{"Z", p}}, 1);
}

Channel pauli(const std::map<std::string, double>& probabilities) {
  if (probabilities.empty()) refuse("pauli", "no Pauli string given");
  const std::size_t k = probabilities.begin()->first.size();
  double total = 0.0;
  for (const auto& [word, q] : probabilities) {
    if (word.empty() || word.size() > kMaxChannelQubits || word.size() != k ||
        word.find_first_not_of("IXYZ") != std::string::npos)
      refuse("pauli", "Pauli string '" + word + "' is not allowed: strings of 1 or 2 letters from I, X, Y, Z, all "
                      "of the same length");
    check_probability("pauli", ("probability of '" + word + "'").c_str(), q);
    total += q;
  }
  if (total > 1.0 + kKrausTolerance) refuse("pauli", "the probabilities sum to " + show(total) + ", allowed at most 1");
  return pauli_mixture("pauli", probabilities, static_cast<int>(k));
}

Channel thermal_relaxation(double t1, double t2, double time) {
  const std::string n = "thermal_relaxation";
  if (!(t1 > 0.0 && std::isfinite(t1))) refuse(n, "T1 is " + show(t1) + ", allowed a finite value > 0");
  if (!(t2 > 0.0 && std::isfinite(t2))) refuse(n, "T2 is " + show(t2) + ", allowed a finite value > 0");
  if (!(t2 <= 2.0 * t1)) refuse(n, "T2 (" + show(t2) + ") exceeds 2 T1 (" + show(2.0 * t1) + "); allowed T2 <= 2 T1");
  if (!(time >= 0.0 && std::isfinite(time))) refuse(n, "time is " + show(time) + ", allowed a finite value >= 0");
  // Amplitude damping with gamma = 1 - exp(-t/T1) leaves coherences at exp(-t/(2 T1)); a phase
  // damping with 1 - lambda = exp(-2t/T2 + t/T1) brings them to exp(-t/T2) (needs T2 <= 2 T1).
  const double gamma = -std::expm1(-time / t1);
  const double lambda = -std::expm1(-2.0 * time / t2 + time / t1);
  const double a = std::sqrt(1.0 - gamma), b = std::sqrt(1.0 - lambda);
  Mat k0(2, 2), k1(2, 2), k2(2, 2);
  k0 << 1, 0, 0, a * b;                       // no decay, no dephasing event
  k1 << 0, std::sqrt(gamma), 0, 0;            // decay |1> -> |0>
  k2 << 0, 0, 0, a * std::sqrt(lambda);       // dephasing event
  std::vector<Mat> ops = {k0};
  if (gamma > 0.0) ops.push_back(k1);
  if (lambda > 0.0) ops.push_back(k2);
  return Channel::kraus(n, std::move(ops));
}

ReadoutError ReadoutError::from(double p00, double p01, double p10, double p11) {
  const std::string n = "readout_error";
  const double p[4] = {p00, p01, p10, p11};
  for (double v : p)
    if (!(v >= 0.0 && v <= 1.0)) refuse(n, "probability " + show(v) + " is outside [0, 1]");
  if (std::abs(p00 + p01 - 1.0) > kKrausTolerance)
    refuse(n, "row 0 (qubit in |0>) sums to " + show(p00 + p01) + ", allowed 1 within 1e-10");
  if (std::abs(p10 + p11 - 1.0) > kKrausTolerance)
    refuse(n, "row 1 (qubit in |1>) sums to " + show(p10 + p11) + ", allowed 1 within 1e-10");
  ReadoutError r;
  r.p[0][0] = p00;
  r.p[0][1] = p01;
  r.p[1][0] = p10;
  r.p[1][1] = p11;
  return r;
}

}  // namespace qlasim::noise
