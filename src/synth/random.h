#pragma once
// Deterministic randomness of the synthetic world: xoshiro256** seeded by splitmix64, and
// stateless hashes for textures and label noise. Never std::*_distribution: their output
// differs between standard libraries, and the world must be byte-identical for a seed.
#include <cmath>
#include <cstdint>

namespace toi::synth {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Hash of up to three integers -> 64 bits (textures, per-object choices, label noise).
inline uint64_t hash3(uint64_t a, uint64_t b = 0, uint64_t c = 0) {
  return splitmix64(a ^ splitmix64(b ^ splitmix64(c)));
}

// Hash -> [0, 1).
inline double unit(uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }

// xoshiro256**: the generator of every random choice of a drive.
class Rng {
 public:
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (auto& s : s_) s = splitmix64(x++ * 0x632be59bd9b4e019ULL + 1);
  }
  uint64_t next() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  double uniform() { return unit(next()); }                              // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int range(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1)); }  // [lo, hi]
  bool chance(double p) { return uniform() < p; }
  // Weighted choice over n weights (index).
  int pick(const double* weights, int n) {
    double total = 0;
    for (int i = 0; i < n; ++i) total += weights[i];
    double r = uniform() * total;
    for (int i = 0; i < n; ++i) {
      if (r < weights[i]) return i;
      r -= weights[i];
    }
    return n - 1;
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

// Fast hash of a lattice point (textures only: one multiply-xorshift round).
inline uint64_t lattice_hash(int64_t ix, int64_t iy, uint64_t salt) {
  uint64_t x = static_cast<uint64_t>(ix) * 0x9e3779b97f4a7c15ULL ^ static_cast<uint64_t>(iy) * 0xc2b2ae3d27d4eb4fULL ^ salt;
  x ^= x >> 32;
  x *= 0xd6e8feb86659fd93ULL;
  x ^= x >> 32;
  return x;
}
inline float lattice_unit(int64_t ix, int64_t iy, uint64_t salt) {
  return static_cast<float>(lattice_hash(ix, iy, salt) >> 40) * (1.0f / 16777216.0f);
}

// Smooth value noise in [-1, 1] on a square lattice of cell size 1 (bilinear, smoothstep).
inline float value_noise(double x, double y, uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  float tx = static_cast<float>(x - fx), ty = static_cast<float>(y - fy);
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float v00 = lattice_unit(ix, iy, salt), v10 = lattice_unit(ix + 1, iy, salt),
              v01 = lattice_unit(ix, iy + 1, salt), v11 = lattice_unit(ix + 1, iy + 1, salt);
  const float a = v00 + tx * (v10 - v00);
  const float b = v01 + tx * (v11 - v01);
  return 2.0f * (a + ty * (b - a)) - 1.0f;
}

// Per-cell white noise in [-1, 1] (grain).
inline float cell_noise(double x, double y, uint64_t salt) {
  return 2.0f * lattice_unit(static_cast<int64_t>(std::floor(x)), static_cast<int64_t>(std::floor(y)), salt) - 1.0f;
}

}  // namespace toi::synth
