// Random numbers for the path tracer. Every value is a pure function of (seed, pixel, sample index,
// dimension), so an image does not depend on the thread count or on the order tiles are rendered in.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>

namespace relief {

inline uint64_t mix64(uint64_t z) {  // SplitMix64's finalizer: a good 64-bit bijective hash
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class pixel_sampler {
 public:
  pixel_sampler() = default;
  pixel_sampler(uint32_t seed, uint32_t x, uint32_t y, uint32_t sample_index)
      : stream_(mix64(mix64(mix64(uint64_t(seed) + 0x9e3779b97f4a7c15ULL) ^ (uint64_t(x) << 32 | y)) ^
                      sample_index)) {}

  float next_1d() { return unit_float(next_bits()); }
  uint64_t next_bits() { return mix64(stream_ ^ (0x9e3779b97f4a7c15ULL * ++dimension_)); }
  // Samples for stochastic texture filtering, on a stream of their own: turning it off leaves
  // every other dimension of the path as it was.
  float next_texture_1d() { return unit_float(mix64(stream_ ^ (0xd1b54a32d192ed03ULL * ++texture_dimension_))); }
  glm::vec2 next_2d() {
    float a = next_1d();
    return {a, next_1d()};
  }

 private:
  static float unit_float(uint64_t bits) { return float(bits >> 40) * 0x1p-24f; }  // 24 random bits: uniform in [0, 1)
  uint64_t stream_ = 0;
  uint64_t dimension_ = 0;
  uint64_t texture_dimension_ = 0;
};

}  // namespace relief
