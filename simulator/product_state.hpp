#pragma once
// A product state u = (x)_q u_q on n qubits, for the rank-one reflections R = I + f|u><u| that
// Plan runs in place of Grover's diffusion (simulator/plan.hpp, PlanOptions::reflections) and
// that a state split over MPI ranks runs the same way (simulator/distributed/): the overlap
// <u|psi> in one pass, then psi += w u in another. The two passes are separate so that a split
// state can sum the overlap over its ranks between them.
#include <span>
#include <vector>

#include "simulator/parallel.hpp"
#include "simulator/state_vector.hpp"

namespace qlasim {

class ProductState {
 public:
  // u holds u_q[0], u_q[1] for q = 0..n-1. Throws InvalidArgument unless u.size() == 2n and
  // 1 <= n <= StateVector::kMaxQubits.
  ProductState(int num_qubits, std::span<const Amp> u);

  int num_qubits() const noexcept { return n_; }
  // <u|a> over the 2^n amplitudes at a: per block of 2^L amplitudes (L = ceil(n/2)), then the
  // blocks in order, so the sum does not depend on the thread count.
  Amp overlap(const Amp* a, const Parallel& parallel = {}) const;
  // a += w u.
  void add_to(Amp* a, Amp w, const Parallel& parallel = {}) const;

 private:
  int n_, L_;
  std::vector<Amp> hi_;       // u's factor of the index bits L..n-1
  std::vector<double> t_;     // u's factor of bits 0..L-1 as doubles (re, im interleaved)
  std::vector<double> r_;     // i times that factor, (-im, re): <lo|v> = sum t v + i sum r v
};

}  // namespace qlasim
