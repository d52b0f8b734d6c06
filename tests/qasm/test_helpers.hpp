#pragma once
// Shared helpers of the OpenQASM tests: independent matrices built by looping over basis states.
#include <Eigen/Dense>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

#include "circuit/qasm/standard_gates.hpp"

namespace qasm_test {

using cplx = std::complex<double>;
using Mat = Eigen::MatrixXcd;
inline constexpr double kPi = std::numbers::pi;
inline const cplx kI{0.0, 1.0};

// The 2^n operator applying `m` (2^k x 2^k, targets[0] = least significant bit of its index) to
// `targets` when every control qubit reads 1 (qubit 0 = least significant bit of a basis index).
inline Mat op(int n, const std::vector<int>& controls, const std::vector<int>& targets, const Mat& m) {
  const long dim = 1L << n;
  Mat u = Mat::Zero(dim, dim);
  for (long j = 0; j < dim; ++j) {
    bool on = true;
    for (int c : controls) on = on && ((j >> c) & 1);
    if (!on) {
      u(j, j) = 1;
      continue;
    }
    long sub = 0, rest = j;
    for (std::size_t t = 0; t < targets.size(); ++t) {
      if ((j >> targets[t]) & 1) sub |= 1L << t;
      rest &= ~(1L << targets[t]);
    }
    for (long r = 0; r < (1L << targets.size()); ++r) {
      long i = rest;
      for (std::size_t t = 0; t < targets.size(); ++t)
        if ((r >> t) & 1) i |= 1L << targets[t];
      u(i, j) = m(r, sub);
    }
  }
  return u;
}

inline Mat m2(cplx a, cplx b, cplx c, cplx d) {
  Mat m(2, 2);
  m << a, b, c, d;
  return m;
}
inline Mat u3(double t, double p, double l) {
  return m2(std::cos(t / 2), -std::exp(kI * l) * std::sin(t / 2), std::exp(kI * p) * std::sin(t / 2),
            std::exp(kI * (p + l)) * std::cos(t / 2));
}
inline Mat X() { return m2(0, 1, 1, 0); }
inline Mat Y() { return m2(0, -kI, kI, 0); }
inline Mat Z() { return m2(1, 0, 0, -1); }
inline Mat H() { return m2(1, 1, 1, -1) / std::sqrt(2.0); }
inline Mat Id() { return m2(1, 0, 0, 1); }
inline Mat phase(double l) { return m2(1, 0, 0, std::exp(kI * l)); }
inline Mat rx(double t) { return std::cos(t / 2) * Id() - kI * std::sin(t / 2) * X(); }
inline Mat ry(double t) { return std::cos(t / 2) * Id() - kI * std::sin(t / 2) * Y(); }
inline Mat rz(double t) { return std::cos(t / 2) * Id() - kI * std::sin(t / 2) * Z(); }
inline Mat sx() { return m2(cplx(1, 1), cplx(1, -1), cplx(1, -1), cplx(1, 1)) / 2.0; }

// max |a - e^{i phi} b| minimised over phi (via the phase of the largest entry of b).
inline double diff_up_to_phase(const Mat& a, const Mat& b) {
  Eigen::Index r = 0, c = 0;
  b.cwiseAbs().maxCoeff(&r, &c);
  const cplx ph = a(r, c) / b(r, c);
  return (a - (ph / std::abs(ph)) * b).cwiseAbs().maxCoeff();
}
inline double diff(const Mat& a, const Mat& b) { return (a - b).cwiseAbs().maxCoeff(); }

inline std::string header2() { return "OPENQASM 2.0;\ninclude \"qelib1.inc\";\n"; }
inline std::string header3() { return "OPENQASM 3.0;\ninclude \"stdgates.inc\";\n"; }

// A program calling the standard gate `g` once in OpenQASM `version` (2 or 3), on the qubits
// n-1, ..., 0 with the angles 0.3, 0.7, 1.1, ...
inline std::string standard_call(const qlasim::qasm::StandardGate& g, int version) {
  const std::string n = std::to_string(g.num_qubits);
  std::string call(g.name);
  for (int i = 0; i < g.num_params; ++i) call += (i ? "," : "(") + std::to_string(0.3 + 0.4 * i);
  if (g.num_params > 0) call += ")";
  for (int q = g.num_qubits - 1; q >= 0; --q) call += (q + 1 == g.num_qubits ? " q[" : ",q[") + std::to_string(q) + "]";
  return (version == 2 ? header2() + "qreg q[" + n + "];\n" : header3() + "qubit[" + n + "] q;\n") + call + ";\n";
}

}  // namespace qasm_test
