#pragma once
// Seeded randomness without global state (the synthetic world, the batch sampler): every draw comes
// from a local std::mt19937_64 whose seed is mixed from several integers (seed, split, scene, frame,
// purpose, step) with splitmix64, so any draw is reproducible on its own. `hash_noise` is a
// stateless integer hash for per-texel / per-pixel noise.
#include <cstdint>
#include <initializer_list>
#include <random>

namespace flexmap {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A seed from several integers (order matters).
inline uint64_t mix_seed(std::initializer_list<uint64_t> parts) {
  uint64_t h = 0x243F6A8885A308D3ull;
  for (uint64_t p : parts) h = splitmix64(h ^ splitmix64(p));
  return h;
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  double uniform(double lo = 0.0, double hi = 1.0) {
    return lo + (hi - lo) * (static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0));
  }
  // Integer in [lo, hi] (inclusive).
  int64_t integer(int64_t lo, int64_t hi) {
    return lo + static_cast<int64_t>(engine_() % static_cast<uint64_t>(hi - lo + 1));
  }
  bool chance(double p) { return uniform() < p; }
  double sign() { return chance(0.5) ? 1.0 : -1.0; }
  uint64_t next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

// Stateless 32-bit hash of two integers and a key (for texture noise).
inline uint32_t hash_noise(int64_t x, int64_t y, uint32_t key) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8DA6B343u ^ static_cast<uint32_t>(y) * 0xD8163841u ^ key * 0xCB1AB31Fu;
  h ^= h >> 15;
  h *= 0x2C1B3C6Du;
  h ^= h >> 12;
  h *= 0x297A2D39u;
  h ^= h >> 15;
  return h;
}

}  // namespace flexmap
