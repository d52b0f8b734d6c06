#include "simulator/parallel.hpp"

#include <algorithm>
#include <cstdlib>
#include <strings.h>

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
int team_size(const Parallel& p, std::uint64_t count) noexcept {
  const int most = team_size(p);
  if (p.threshold < 2 || most <= 1) return most;
  const std::uint64_t by_work = std::max<std::uint64_t>(1, count / (p.threshold / 2));
  return by_work < static_cast<std::uint64_t>(most) ? static_cast<int>(by_work) : most;
}
}  // namespace detail

WaitPolicy wait_policy() noexcept {
  const char* env = std::getenv("OMP_WAIT_POLICY");
  const char* mine = std::getenv("QLASIM_SET_WAIT_POLICY");
  if (env == nullptr || *env == '\0')
    return std::getenv("GOMP_SPINCOUNT") != nullptr ? WaitPolicy{"default", "GOMP_SPINCOUNT from the environment"}
                                                    : WaitPolicy{"default", "libgomp default"};
  const bool passive = strcasecmp(env, "passive") == 0, active = strcasecmp(env, "active") == 0;
  const char* policy = passive ? "passive" : active ? "active" : "default";
  return {policy, (mine != nullptr && passive) ? "set by qlasim" : "environment"};
}

int parallel_threads(const Parallel& p) noexcept { return detail::team_size(p); }

}  // namespace qlasim
