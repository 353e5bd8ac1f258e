#include "flip.h"

#include "film.h"
#include "texture.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace relief {

namespace {

using glm::vec3;

constexpr float pi = 3.14159265358979323846f;
const vec3 d65_white(0.950428545f, 1.0f, 1.088900371f);


vec3 linear_rgb_to_xyz(vec3 c) {
  return {0.4123908f * c.x + 0.3575843f * c.y + 0.1804808f * c.z, 0.2126390f * c.x + 0.7151687f * c.y + 0.0721923f * c.z,
          0.0193308f * c.x + 0.1191948f * c.y + 0.9505322f * c.z};
}
vec3 xyz_to_linear_rgb(vec3 c) {
  return {3.2409699f * c.x - 1.5373832f * c.y - 0.4986108f * c.z, -0.9692436f * c.x + 1.8759675f * c.y + 0.0415551f * c.z,
          0.0556301f * c.x - 0.2039770f * c.y + 1.0569715f * c.z};
}
// YCxCz: the linear opponent space the contrast sensitivity functions are defined in.
vec3 xyz_to_ycxcz(vec3 c) {
  c /= d65_white;
  return {116 * c.y - 16, 500 * (c.x - c.y), 200 * (c.y - c.z)};
}
vec3 ycxcz_to_xyz(vec3 c) {
  float y = (c.x + 16) / 116;
  return vec3(y + c.y / 500, y, y - c.z / 200) * d65_white;
}
vec3 xyz_to_lab(vec3 c) {
  c /= d65_white;
  const float delta = 6.0f / 29, delta3 = delta * delta * delta, factor = 1 / (3 * delta * delta);
  auto f = [&](float t) { return t > delta3 ? std::cbrt(t) : factor * t + 4.0f / 29; };
  vec3 t(f(c.x), f(c.y), f(c.z));
  return {116 * t.y - 16, 500 * (t.x - t.y), 200 * (t.y - t.z)};
}
vec3 hunt(vec3 lab) { return {lab.x, 0.01f * lab.x * lab.y, 0.01f * lab.x * lab.z}; }
float hyab(vec3 a, vec3 b) {
  vec3 d = a - b;
  return std::abs(d.x) + std::sqrt(d.y * d.y + d.z * d.z);
}

// A separable 2-D filter: a sum of terms weight * g(x) g(y) (several for the blue-yellow CSF).
struct separable_filter {
  int radius = 0;
  std::vector<std::vector<float>> rows;  // 2 * radius + 1 taps per term
  std::vector<float> weights;
};

// The spatial contrast sensitivity function of a channel as a sum of Gaussians in degrees of visual
// angle: a1 sqrt(pi / b1) exp(-pi^2 r^2 / b1) + a2 sqrt(pi / b2) exp(-pi^2 r^2 / b2), normalised to 1.
separable_filter csf_filter(float ppd, float a1, float b1, float a2, float b2) {
  const float largest_b = 0.04f;  // the widest of the three channels' filters sets one radius for all
  separable_filter f;
  f.radius = int(std::ceil(3 * std::sqrt(largest_b / (2 * pi * pi)) * ppd));
  float total = 0;
  for (auto [a, b] : {std::pair<float, float>{a1, b1}, {a2, b2}}) {
    if (a == 0) continue;
    std::vector<float> row(size_t(2 * f.radius + 1));
    float sum = 0;
    for (int x = -f.radius; x <= f.radius; ++x) {
      float d = x / ppd;
      row[size_t(x + f.radius)] = std::exp(-pi * pi * d * d / b);
      sum += row[size_t(x + f.radius)];
    }
    float weight = a * std::sqrt(pi / b);
    total += weight * sum * sum;
    f.rows.push_back(row);
    f.weights.push_back(weight);
  }
  for (float& w : f.weights) w /= total;
  return f;
}

// Convolution with replicated borders: rows first, then columns.
std::vector<float> convolve(const std::vector<float>& image, int w, int h, const std::vector<float>& horizontal,
                            const std::vector<float>& vertical) {
  int r = int(horizontal.size() / 2);
  std::vector<float> tmp(image.size()), out(image.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float s = 0;
      for (int k = -r; k <= r; ++k) s += horizontal[size_t(k + r)] * image[size_t(y) * w + std::clamp(x + k, 0, w - 1)];
      tmp[size_t(y) * w + x] = s;
    }
  r = int(vertical.size() / 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float s = 0;
      for (int k = -r; k <= r; ++k) s += vertical[size_t(k + r)] * tmp[size_t(std::clamp(y + k, 0, h - 1)) * w + x];
      out[size_t(y) * w + x] = s;
    }
  return out;
}

std::vector<float> apply(const separable_filter& f, const std::vector<float>& image, int w, int h) {
  std::vector<float> out(image.size(), 0);
  for (size_t t = 0; t < f.rows.size(); ++t) {
    std::vector<float> term = convolve(image, w, h, f.rows[t], f.rows[t]);
    for (size_t i = 0; i < out.size(); ++i) out[i] += f.weights[t] * term[i];
  }
  return out;
}

// The human edge (first derivative) and point (second derivative) detectors: a Gaussian of standard
// deviation half the 0.082-degree peak-to-trough width, positive and negative weights normalised to
// +1 and -1. Returns the magnitude of the (x, y) response per pixel.
std::vector<float> feature_magnitude(const std::vector<float>& achromatic, int w, int h, float ppd, bool points) {
  const float sd = 0.5f * 0.082f * ppd;
  const int radius = int(std::ceil(3 * sd));
  std::vector<float> g(size_t(2 * radius + 1)), d(size_t(2 * radius + 1));
  float g_sum = 0, positive = 0, negative = 0;
  for (int x = -radius; x <= radius; ++x) {
    float gx = std::exp(-float(x * x) / (2 * sd * sd));
    g[size_t(x + radius)] = gx;
    g_sum += gx;
    float v = points ? (x * x / (sd * sd) - 1) * gx : -x * gx;
    d[size_t(x + radius)] = v;
    (v > 0 ? positive : negative) += v;
  }
  for (float& v : g) v /= g_sum;
  for (float& v : d) v = v > 0 ? v / positive : v < 0 ? v / -negative : 0;
  std::vector<float> fx = convolve(achromatic, w, h, d, g), fy = convolve(achromatic, w, h, g, d);
  std::vector<float> magnitude(achromatic.size());
  for (size_t i = 0; i < magnitude.size(); ++i) magnitude[i] = std::sqrt(fx[i] * fx[i] + fy[i] * fy[i]);
  return magnitude;
}

struct prepared {
  std::vector<vec3> lab;          // filtered, Hunt-adjusted CIELAB
  std::vector<float> edges, points;
};

prepared prepare(const std::vector<vec3>& srgb, int w, int h, float ppd, const separable_filter filters[3]) {
  size_t n = srgb.size();
  std::vector<float> channel[3];
  for (auto& c : channel) c.resize(n);
  std::vector<float> achromatic(n);
  for (size_t i = 0; i < n; ++i) {
    vec3 linear(srgb_to_linear(srgb[i].x), srgb_to_linear(srgb[i].y), srgb_to_linear(srgb[i].z));
    vec3 o = xyz_to_ycxcz(linear_rgb_to_xyz(linear));
    channel[0][i] = o.x, channel[1][i] = o.y, channel[2][i] = o.z;
    achromatic[i] = (o.x + 16) / 116;
  }
  prepared p;
  std::vector<float> filtered[3];
  for (int c = 0; c < 3; ++c) filtered[c] = apply(filters[c], channel[c], w, h);
  p.lab.resize(n);
  for (size_t i = 0; i < n; ++i) {
    vec3 linear = glm::clamp(xyz_to_linear_rgb(ycxcz_to_xyz({filtered[0][i], filtered[1][i], filtered[2][i]})), vec3(0), vec3(1));
    p.lab[i] = hunt(xyz_to_lab(linear_rgb_to_xyz(linear)));
  }
  p.edges = feature_magnitude(achromatic, w, h, ppd, false);
  p.points = feature_magnitude(achromatic, w, h, ppd, true);
  return p;
}

// The ACES filmic fit (Narkowicz) with its 0.6 pre-exposure folded in, as HDR-FLIP uses it.
constexpr float aces[6] = {0.6f * 0.6f * 2.51f, 0.6f * 0.03f, 0, 0.6f * 0.6f * 2.43f, 0.6f * 0.59f, 0.14f};
float tone_map(float x) {
  x = std::max(x, 0.0f);
  return std::clamp((aces[0] * x * x + aces[1] * x + aces[2]) / (aces[3] * x * x + aces[4] * x + aces[5]), 0.0f, 1.0f);
}
// The input that tone maps to t.
float inverse_tone_map(float t) {
  float c0 = (aces[1] - aces[4] * t) / (aces[0] - aces[3] * t), c1 = (aces[2] - aces[5] * t) / (aces[0] - aces[3] * t);
  return -0.5f * c0 + std::sqrt(0.25f * c0 * c0 - c1);
}

}  // namespace

glm::vec3 flip_false_colour(float error) {
  const vec3 stops[5] = {{0.0f, 0.0f, 0.015f}, {0.34f, 0.06f, 0.43f}, {0.73f, 0.21f, 0.33f}, {0.98f, 0.55f, 0.04f}, {0.99f, 1.0f, 0.64f}};
  float x = std::clamp(error, 0.0f, 1.0f) * 4;
  int i = std::min(int(x), 3);
  return glm::mix(stops[i], stops[i + 1], x - i);
}

float flip_default_pixels_per_degree() { return 0.7f * 3840 / 0.7f * pi / 180; }

std::vector<float> ldr_flip(const std::vector<vec3>& reference, const std::vector<vec3>& test, int w, int h, float ppd) {
  const separable_filter filters[3] = {csf_filter(ppd, 1, 0.0047f, 0, 1e-5f), csf_filter(ppd, 1, 0.0053f, 0, 1e-5f),
                                       csf_filter(ppd, 34.1f, 0.04f, 13.5f, 0.025f)};
  prepared r = prepare(reference, w, h, ppd, filters), t = prepare(test, w, h, ppd, filters);
  const float qc = 0.7f, qf = 0.5f, pc = 0.4f, pt = 0.95f;
  // The largest colour difference, between Hunt-adjusted green and blue, scales the colour error.
  const float cmax = std::pow(hyab(hunt(xyz_to_lab(linear_rgb_to_xyz({0, 1, 0}))), hunt(xyz_to_lab(linear_rgb_to_xyz({0, 0, 1})))), qc);
  std::vector<float> out(reference.size());
  for (size_t i = 0; i < out.size(); ++i) {
    float e = std::pow(hyab(r.lab[i], t.lab[i]), qc);
    float colour = e < pc * cmax ? pt / (pc * cmax) * e : pt + (e - pc * cmax) / (cmax - pc * cmax) * (1 - pt);
    float feature = std::max(std::abs(r.edges[i] - t.edges[i]), std::abs(r.points[i] - t.points[i]));
    feature = std::pow(feature / std::sqrt(2.0f), qf);
    out[i] = std::pow(colour, 1 - feature);
  }
  return out;
}

std::vector<float> hdr_flip(const std::vector<vec3>& reference, const std::vector<vec3>& test, int w, int h, float ppd) {
  // The exposure range: from the one that maps the brightest reference pixel to 0.85 to the one that
  // maps its median to 0.85, in whole stops (at least two exposures).
  std::vector<float> luminance(reference.size());
  for (size_t i = 0; i < reference.size(); ++i)
    luminance[i] = std::max(0.0f, 0.2126f * reference[i].x + 0.7152f * reference[i].y + 0.0722f * reference[i].z);
  float brightest = luminance.empty() ? 0 : *std::max_element(luminance.begin(), luminance.end());
  std::nth_element(luminance.begin(), luminance.begin() + luminance.size() / 2, luminance.end());
  float median = luminance.empty() ? 0 : luminance[luminance.size() / 2];
  const float x = inverse_tone_map(0.85f);
  float start = brightest > 0 ? std::log2(x / brightest) : 0;
  float stop = median > 0 ? std::log2(x / median) : start;
  int exposures = std::max(2, int(std::ceil(stop - start)));
  float step = (stop - start) / float(exposures - 1);
  std::vector<float> worst(reference.size(), 0);
  std::vector<vec3> r(reference.size()), t(test.size());
  for (int e = 0; e < exposures; ++e) {
    float scale = std::exp2(start + e * step);
    auto map = [&](vec3 c) {
      return vec3(linear_to_srgb(tone_map(scale * c.x)), linear_to_srgb(tone_map(scale * c.y)),
                  linear_to_srgb(tone_map(scale * c.z)));
    };
    for (size_t i = 0; i < r.size(); ++i) r[i] = map(reference[i]), t[i] = map(test[i]);
    std::vector<float> ldr = ldr_flip(r, t, w, h, ppd);
    for (size_t i = 0; i < worst.size(); ++i) worst[i] = std::max(worst[i], ldr[i]);
  }
  return worst;
}

}  // namespace relief
