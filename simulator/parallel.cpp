#include "simulator/parallel.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace qlasim {

bool have_openmp() noexcept {
#ifdef _OPENMP
  return true;
#else
  return false;
#endif
}

namespace detail {
int team_size(const Parallel& p) noexcept {
#ifdef _OPENMP
  return p.threads > 0 ? p.threads : omp_get_max_threads();
#else
  (void)p;
  return 1;
#endif
}
}  // namespace detail

int parallel_threads(const Parallel& p) noexcept { return detail::team_size(p); }

}  // namespace qlasim
