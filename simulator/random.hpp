#pragma once
// The one random generator type of qlasim, and a portable draw in [0, 1).
#include <cstdint>
#include <random>

namespace qlasim {

using Rng = std::mt19937_64;

// 53 random bits -> a double in [0, 1); the same on every platform (unlike uniform_real_distribution).
inline double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace qlasim
