// Random numbers for the path tracer. Every value is a pure function of (seed, pixel, sample index,
// dimension), so an image does not depend on the thread count or on the order tiles are rendered in.
//
// Two patterns. `independent`: every value a hash (white noise). `sobol` (the default, as Cycles'
// Sobol-Burley and pbrt-v4's padded Sobol sampler): each call of next_1d or next_2d is a dimension
// of its own, read from the first one or two dimensions of the Sobol sequence, whose points are
// stratified in every elementary interval at power-of-two sample counts. Each pixel and dimension
// shuffles the sample order and Owen-scrambles the values with hashes of its own (Burley 2020,
// "Practical Hash-based Owen Scrambling", with Vegdahl's Laine-Karras hash): pixels and dimensions
// stay uncorrelated, and every value is uniform, so the estimate is unbiased as with white noise,
// only less noisy.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>

namespace relief {

enum class sample_pattern { independent, sobol };

inline uint64_t mix64(uint64_t z) {  // SplitMix64's finalizer: a good 64-bit bijective hash
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

namespace sobol {

inline uint32_t reverse_bits(uint32_t x) {
  x = __builtin_bswap32(x);  // the bytes reversed (GCC's and Clang's), then the bits within them
  x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
  x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
  return ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
}

// A random permutation of 32-bit values in which each bit depends only on the bits below it (an Owen
// scramble of the reversed digits), keyed by `seed`.
inline uint32_t laine_karras_permutation(uint32_t x, uint32_t seed) {
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  return x;
}

// Owen scrambling in base 2 of a value in [0, 2^32): each bit flipped by a hash of the bits above it.
inline uint32_t owen_scramble(uint32_t x, uint32_t seed) { return reverse_bits(laine_karras_permutation(reverse_bits(x), seed)); }

// The Sobol sequence's second dimension (primitive polynomial x + 1): the generator matrix's columns
// are 2^31, and each next one is the last one xor itself shifted right once (Pascal's triangle mod 2).
// The xor of the columns an index selects, a byte of the index at a time from tables: a loop over
// the bits of a shuffled index (random bits) mispredicted half its branches, and made renders 20-40%
// slower.
// `reversed`: the value's bits reversed, as Owen scrambling takes it.
struct second_dimension_tables {
  uint32_t byte[4][256] = {};
  constexpr explicit second_dimension_tables(bool reversed) {
    uint32_t columns[32] = {};
    uint32_t column = 0x80000000u;
    for (int bit = 0; bit < 32; ++bit, column ^= column >> 1) {
      uint32_t c = column;
      if (reversed) {
        c = 0;
        for (int k = 0; k < 32; ++k) c |= (column >> k & 1u) << (31 - k);
      }
      columns[bit] = c;
    }
    for (int b = 0; b < 4; ++b)
      for (int value = 0; value < 256; ++value)
        for (int bit = 0; bit < 8; ++bit)
          if (value & (1 << bit)) byte[b][value] ^= columns[8 * b + bit];
  }
  uint32_t operator()(uint32_t index) const {
    return byte[0][index & 0xff] ^ byte[1][(index >> 8) & 0xff] ^ byte[2][(index >> 16) & 0xff] ^ byte[3][index >> 24];
  }
};
inline constexpr second_dimension_tables second_dimension{false};
inline constexpr second_dimension_tables reversed_second_dimension{true};  // reverse_bits(second_dimension(i))

inline float to_unit(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // 24 bits: in [0, 1) as a float

}  // namespace sobol

// The hashes of a pixel's Sobol dimensions, shared by its samples: each sample draws the same
// dimensions, so they are made once a pixel (on first use) instead of once a sample; the values do
// not change. One per pixel at a time, on one thread.
class pixel_dimension_hashes {
 public:
  static constexpr int cached = 64;
  struct hashes {
    uint64_t h;         // shuffles the index (low 32 bits) and scrambles the first coordinate (high)
    uint32_t scramble;  // scrambles a 2D draw's second coordinate
  };
  static hashes make(uint64_t pixel, uint64_t dimension) {
    const uint64_t h = mix64(pixel ^ (0x9e3779b97f4a7c15ULL * dimension));
    return {h, uint32_t(mix64(h) >> 32)};
  }
  // `dimension` from 1; `pixel` the same for every call until reset().
  const hashes& get(uint64_t pixel, uint64_t dimension) {
    const int i = int(dimension - 1);
    if (!(made_ >> i & 1)) made_ |= uint64_t(1) << i, at_[i] = make(pixel, dimension);
    return at_[i];
  }
  void reset() { made_ = 0; }

 private:
  uint64_t made_ = 0;
  hashes at_[cached];
};

class pixel_sampler {
 public:
  pixel_sampler() = default;
  // `shared`: the pixel's dimension hashes, kept by the caller across the pixel's samples (optional).
  pixel_sampler(uint32_t seed, uint32_t x, uint32_t y, uint32_t sample_index,
                sample_pattern pattern = sample_pattern::independent, pixel_dimension_hashes* shared = nullptr)
      : pixel_(mix64(mix64(uint64_t(seed) + 0x9e3779b97f4a7c15ULL) ^ (uint64_t(x) << 32 | y))),
        stream_(mix64(pixel_ ^ sample_index)),
        reversed_index_(sobol::reverse_bits(sample_index)),
        pattern_(pattern),
        shared_(shared) {}

  float next_1d() {
    if (pattern_ == sample_pattern::independent) return unit_float(next_bits());
    // The first dimension of Sobol is the reversed index: of the shuffled index, the reversed
    // permutation itself; then scrambled.
    const uint64_t h = dimension_hashes().h;
    return sobol::to_unit(sobol::owen_scramble(reversed_shuffled_index(h), uint32_t(h >> 32)));
  }
  glm::vec2 next_2d() {
    if (pattern_ == sample_pattern::independent) {
      float a = next_1d();
      return {a, next_1d()};
    }
    // owen_scramble(x) = reverse(permute(reverse(x))): where the reversed value is at hand (the
    // shuffled index, the table's reversed column sums), the scramble starts from it.
    const pixel_dimension_hashes::hashes d = dimension_hashes();
    const uint64_t h = d.h;
    const uint32_t i = sobol::reverse_bits(reversed_shuffled_index(h)), scramble = d.scramble;
    return {sobol::to_unit(sobol::reverse_bits(sobol::laine_karras_permutation(i, uint32_t(h >> 32)))),
            sobol::to_unit(sobol::reverse_bits(sobol::laine_karras_permutation(sobol::reversed_second_dimension(i), scramble)))};
  }
  // 64 random bits (seeds for random walks), white noise in either pattern; uses up a dimension.
  uint64_t next_bits() { return mix64(stream_ ^ (0x9e3779b97f4a7c15ULL * ++dimension_)); }
  // Samples for stochastic texture filtering, on a stream of their own: turning it off leaves
  // every other dimension of the path as it was.
  float next_texture_1d() { return unit_float(mix64(stream_ ^ (0xd1b54a32d192ed03ULL * ++texture_dimension_))); }

 private:
  static float unit_float(uint64_t bits) { return float(bits >> 40) * 0x1p-24f; }  // 24 random bits: uniform in [0, 1)
  // The pixel's hashes for the next dimension: the same for all of the pixel's samples.
  pixel_dimension_hashes::hashes dimension_hashes() {
    ++dimension_;
    if (shared_ && dimension_ <= uint64_t(pixel_dimension_hashes::cached)) return shared_->get(pixel_, dimension_);
    return pixel_dimension_hashes::make(pixel_, dimension_);
  }
  // The sample's place in this dimension's order, bits reversed: the index Owen-scrambled, which
  // keeps every power-of-two prefix of the samples stratified (Burley 2020, section 4).
  uint32_t reversed_shuffled_index(uint64_t h) const { return sobol::laine_karras_permutation(reversed_index_, uint32_t(h)); }

  uint64_t pixel_ = 0;
  uint64_t stream_ = 0;
  uint32_t reversed_index_ = 0;
  sample_pattern pattern_ = sample_pattern::independent;
  pixel_dimension_hashes* shared_ = nullptr;
  uint64_t dimension_ = 0;
  uint64_t texture_dimension_ = 0;
};

}  // namespace relief
