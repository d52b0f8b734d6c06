// A program built against an installed qlasim: a Bell state and one QLA register circuit.
#include <cstdio>

#include "qla/compiler.hpp"
#include "simulator/measure.hpp"
#include "simulator/run.hpp"

int main() {
  qlasim::Circuit bell(2);
  bell.append(qlasim::gates::h(0)).append(qlasim::gates::cx(0, 1));
  qlasim::Rng rng(1);
  const std::vector<double> p = qlasim::probabilities(*qlasim::run_circuit(bell, 0, rng).state);
  const qlasim::Circuit reg = qlasim::qla::register_circuit(qlasim::qla::register_spec(4, 3, 1), 1);
  std::printf("bell %.3f %.3f %.3f %.3f; register %zu gates\n", p[0], p[1], p[2], p[3], reg.size());
}
