// The sampler's patterns: scrambled Sobol points are stratified at every power-of-two count and
// uniform and uncorrelated across pixels and dimensions; white noise is the hash stream it was.
#include "sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace relief;

namespace {

// The first `count` samples of one pixel, each drawing `dimension` 2D values first.
std::vector<glm::vec2> pixel_points(uint32_t x, uint32_t y, int count, int dimension, bool one_d = false) {
  std::vector<glm::vec2> points;
  for (int i = 0; i < count; ++i) {
    pixel_sampler s(7, x, y, uint32_t(i), sample_pattern::sobol);
    for (int d = 0; d < dimension; ++d) s.next_2d();
    points.push_back(one_d ? glm::vec2(s.next_1d(), 0) : s.next_2d());
  }
  return points;
}

}  // namespace

TEST(Sampler, SobolPointsFillEveryElementaryIntervalOnceAtPowersOfTwo) {
  // A (0, 2)-sequence: the first 2^k points put one point in each of the 2^k boxes of every shape
  // 2^-a x 2^-(k-a). White noise leaves some boxes empty at once.
  for (uint32_t pixel : {0u, 5u, 123u})
    for (int dimension : {0, 1, 4}) {
      const std::vector<glm::vec2> points = pixel_points(pixel, pixel * 3 + 1, 256, dimension);
      for (int k = 0; k <= 8; ++k) {
        const int n = 1 << k;
        for (int a = 0; a <= k; ++a) {
          const int columns = 1 << a, rows = 1 << (k - a);
          std::vector<int> boxes(size_t(n), 0);
          for (int i = 0; i < n; ++i) {
            const int bx = std::min(columns - 1, int(points[size_t(i)].x * columns));
            const int by = std::min(rows - 1, int(points[size_t(i)].y * rows));
            ++boxes[size_t(by * columns + bx)];
          }
          for (int count : boxes)
            ASSERT_EQ(count, 1) << "pixel " << pixel << ", dimension " << dimension << ": " << n << " points in boxes of "
                                << columns << " x " << rows;
        }
      }
      const std::vector<glm::vec2> line = pixel_points(pixel, pixel * 3 + 1, 256, dimension, true);
      for (int k = 0; k <= 8; ++k) {
        std::vector<int> bins(size_t(1) << k, 0);
        for (int i = 0; i < (1 << k); ++i) ++bins[size_t(line[size_t(i)].x * (1 << k))];
        for (int count : bins) ASSERT_EQ(count, 1) << "1D dimension " << dimension << ", " << (1 << k) << " samples";
      }
    }
}

TEST(Sampler, SobolValuesAreUniformAndUncorrelatedAcrossPixelsAndDimensions) {
  // One sample index over many pixels: each pixel scrambles and shuffles on its own, so the values
  // are independent uniform draws (mean 1/2, variance 1/12, no correlation between dimensions).
  const int pixels = 1 << 14;
  for (uint32_t index : {0u, 1u, 6u}) {
    double sum[4] = {0, 0, 0, 0}, squares[4] = {0, 0, 0, 0}, products = 0, consecutive = 0;
    std::vector<int> histogram(16, 0);
    for (int p = 0; p < pixels; ++p) {
      pixel_sampler s(3, uint32_t(p % 128), uint32_t(p / 128), index, sample_pattern::sobol);
      const glm::vec2 a = s.next_2d(), b = s.next_2d();
      const float v[4] = {a.x, a.y, b.x, b.y};
      for (int d = 0; d < 4; ++d) sum[d] += v[d], squares[d] += double(v[d]) * v[d];
      products += double(a.x - 0.5f) * (b.x - 0.5f);
      consecutive += double(a.x - 0.5f) * (a.y - 0.5f);
      ++histogram[size_t(v[0] * 16)];
    }
    // Standard errors: mean 1/sqrt(12 N) = 0.0023, so 0.01 is over 4 of them.
    for (int d = 0; d < 4; ++d) {
      EXPECT_NEAR(sum[d] / pixels, 0.5, 0.01) << "index " << index << ", coordinate " << d;
      EXPECT_NEAR(squares[d] / pixels - std::pow(sum[d] / pixels, 2), 1.0 / 12, 0.004);
    }
    EXPECT_NEAR(products / pixels, 0, 0.004) << "dimensions 1 and 2 correlated";
    EXPECT_NEAR(consecutive / pixels, 0, 0.004) << "the two coordinates of a point correlated";
    for (int count : histogram) EXPECT_NEAR(count, pixels / 16, 5 * std::sqrt(pixels / 16.0));
  }
}

TEST(Sampler, WhiteNoiseIsTheSeededHashStream) {
  // Every value a hash of (seed, pixel, sample, dimension): what renders with "sampler": "independent"
  // were made with.
  const uint64_t stream = mix64(mix64(mix64(uint64_t(9) + 0x9e3779b97f4a7c15ULL) ^ (uint64_t(4) << 32 | 5)) ^ 6);
  pixel_sampler s(9, 4, 5, 6, sample_pattern::independent);
  for (uint64_t d = 1; d <= 3; ++d)
    EXPECT_EQ(s.next_1d(), float(mix64(stream ^ (0x9e3779b97f4a7c15ULL * d)) >> 40) * 0x1p-24f);
  pixel_sampler a(9, 4, 5, 6), b(9, 4, 5, 7);
  EXPECT_NE(a.next_1d(), b.next_1d());
}

TEST(Sampler, TheSamePixelSampleAndDimensionGiveTheSameValue) {
  pixel_sampler a(1, 2, 3, 4, sample_pattern::sobol), b(1, 2, 3, 4, sample_pattern::sobol);
  for (int d = 0; d < 8; ++d) {
    EXPECT_EQ(a.next_1d(), b.next_1d());
    EXPECT_EQ(a.next_2d(), b.next_2d());
  }
  pixel_sampler other_seed(2, 2, 3, 4, sample_pattern::sobol), fresh(1, 2, 3, 4, sample_pattern::sobol);
  EXPECT_NE(other_seed.next_2d(), fresh.next_2d());
}

TEST(Sampler, BitsReverse) {
  EXPECT_EQ(sobol::reverse_bits(1u), 0x80000000u);
  EXPECT_EQ(sobol::reverse_bits(0x12345678u), 0x1e6a2c48u);
  for (uint32_t x : {0u, 3u, 0xdeadbeefu}) EXPECT_EQ(sobol::reverse_bits(sobol::reverse_bits(x)), x);
}

TEST(Sampler, SecondSobolDimensionIsTheXorOfItsGeneratorColumns) {
  // The matrix's columns: 2^31, then each the last xor itself shifted right once.
  for (uint32_t index : {0u, 1u, 2u, 3u, 5u, 255u, 256u, 0x12345678u, 0xdeadbeefu, 0xffffffffu}) {
    uint32_t expected = 0, column = 0x80000000u;
    for (int bit = 0; bit < 32; ++bit, column ^= column >> 1)
      if (index >> bit & 1) expected ^= column;
    EXPECT_EQ(sobol::second_dimension(index), expected) << index;
    EXPECT_EQ(sobol::reversed_second_dimension(index), sobol::reverse_bits(expected)) << index;
  }
  // Its first points in index order (not Gray-code order): 0, 1/2, 3/4, 1/4, 5/8, 1/8.
  const float first[6] = {0, 0.5f, 0.75f, 0.25f, 0.625f, 0.125f};
  for (uint32_t i = 0; i < 6; ++i) EXPECT_EQ(sobol::to_unit(sobol::second_dimension(i)), first[i]) << i;
}

TEST(Sampler, SharedDimensionHashesGiveTheSameValues) {
  // A pixel's samples share its dimensions' hashes (made once); past the cache's 64 they are made
  // each time. Either way the values are those of a sampler on its own.
  pixel_dimension_hashes shared;
  for (uint32_t index = 0; index < 8; ++index) {
    pixel_sampler alone(5, 17, 3, index, sample_pattern::sobol), with(5, 17, 3, index, sample_pattern::sobol, &shared);
    for (int d = 0; d < 40; ++d) {
      ASSERT_EQ(alone.next_2d(), with.next_2d()) << "index " << index << ", draw " << d;
      ASSERT_EQ(alone.next_1d(), with.next_1d()) << "index " << index << ", draw " << d;
    }
  }
}
