#include "texture.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

namespace relief {

glm::vec2 rotated_uv_transform(const uv_transform& transform, glm::vec2 uv) {
  float angle = glm::radians(transform.rotation);
  float c = std::cos(angle), s = std::sin(angle);
  glm::vec2 scaled = uv * transform.scale;
  glm::vec2 rotated = {c * scaled.x - s * scaled.y, s * scaled.x + c * scaled.y};
  return rotated + transform.offset;
}

static int wrap_index(int i, int n, texture_wrap wrap) {
  switch (wrap) {
    case texture_wrap::repeat: {
      int m = i % n;
      return m < 0 ? m + n : m;
    }
    case texture_wrap::clamp: return i < 0 ? 0 : (i >= n ? n - 1 : i);
    case texture_wrap::mirror: {
      int period = 2 * n;
      int m = i % period;
      if (m < 0) m += period;
      return m < n ? m : period - 1 - m;
    }
  }
  return 0;
}

glm::vec4 sample_bilinear(const texture_image& image, glm::vec2 uv, texture_wrap wrap_u, texture_wrap wrap_v) {
  if (image.width <= 0 || image.height <= 0) return glm::vec4(0);
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = glm::vec2(0);
  // Continuous texel coordinates with texel centres at integer + 0.5; flip v to image rows.
  float x = uv.x * image.width - 0.5f;
  float y = (1 - uv.y) * image.height - 0.5f;
  float fx = std::floor(x), fy = std::floor(y);
  float tx = x - fx, ty = y - fy;
  // Keep the integer conversion in range for absurd UVs.
  double limit = 1 << 30;
  int x0 = int(std::fmax(-limit, std::fmin(limit, double(fx))));
  int y0 = int(std::fmax(-limit, std::fmin(limit, double(fy))));
  int xa = wrap_index(x0, image.width, wrap_u), xb = wrap_index(x0 + 1, image.width, wrap_u);
  int ya = wrap_index(y0, image.height, wrap_v), yb = wrap_index(y0 + 1, image.height, wrap_v);
  const auto& t = image.texels;
  size_t w = size_t(image.width);
  glm::vec4 top = t[ya * w + xa] * (1 - tx) + t[ya * w + xb] * tx;
  glm::vec4 bottom = t[yb * w + xa] * (1 - tx) + t[yb * w + xb] * tx;
  return top * (1 - ty) + bottom * ty;
}

glm::vec4 sample_closest(const texture_image& image, glm::vec2 uv, texture_wrap wrap_u, texture_wrap wrap_v) {
  if (image.width <= 0 || image.height <= 0) return glm::vec4(0);
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = glm::vec2(0);
  // Texel i covers [i, i + 1) in continuous texel coordinates; flip v to image rows.
  double limit = 1 << 30;
  int x = int(std::fmax(-limit, std::fmin(limit, std::floor(double(uv.x) * image.width))));
  int y = int(std::fmax(-limit, std::fmin(limit, std::floor((1 - double(uv.y)) * image.height))));
  x = wrap_index(x, image.width, wrap_u);
  y = wrap_index(y, image.height, wrap_v);
  return image.texels[size_t(y) * size_t(image.width) + size_t(x)];
}

// The in-memory lookup a binding asks for.
static glm::vec4 sample_image(const texture_binding& texture, glm::vec2 st) {
  return texture.interpolation == texture_interpolation::closest
             ? sample_closest(*texture.image, st, texture.wrap_u, texture.wrap_v)
             : sample_bilinear(*texture.image, st, texture.wrap_u, texture.wrap_v);
}

static OIIO::TextureOpt::Wrap oiio_wrap(texture_wrap wrap) {
  switch (wrap) {
    case texture_wrap::clamp: return OIIO::TextureOpt::WrapClamp;
    case texture_wrap::mirror: return OIIO::TextureOpt::WrapMirror;
    default: return OIIO::TextureOpt::WrapPeriodic;
  }
}

// Each thread looks textures up in a TextureSystem of its own. With one shared system every lookup
// writes to tiles all threads read (OIIO marks each tile a lookup uses), and the cache lines bounce:
// two threads replaying the dicer's height lookups ran x1.28 as fast as one, with a system each x1.68
// (the default scene's tessellation scaled x1.48-1.68, then x1.90-2.00). The price is a tile cache
// per thread; each gets an equal share of the shared system's memory budget.
namespace {
struct private_textures {
  OIIO::TextureSystem* system = nullptr;
  std::unordered_map<OIIO::TextureSystem::TextureHandle*, OIIO::TextureSystem::TextureHandle*> handles;  // shared -> own
};

// Systems pass from threads that end to threads that start and are never destroyed: OIIO 2.4's
// TextureSystem::destroy frees a private system with the wrong size (AddressSanitizer:
// new-delete-type-mismatch). The pool is never freed either, so the systems stay reachable.
std::mutex pool_mutex;
std::vector<private_textures*>* const pool = new std::vector<private_textures*>;

struct thread_textures {
  private_textures* textures = nullptr;
  OIIO::TextureSystem::Perthread* perthread = nullptr;
  ~thread_textures() {
    if (!textures) return;
    std::lock_guard<std::mutex> lock(pool_mutex);
    pool->push_back(textures);
  }
};

struct thread_lookup {
  OIIO::TextureSystem* system;
  OIIO::TextureSystem::TextureHandle* handle;
  OIIO::TextureSystem::Perthread* perthread;
};

private_textures* acquire_private_textures(OIIO::TextureSystem* shared) {
  {
    std::lock_guard<std::mutex> lock(pool_mutex);
    if (!pool->empty()) {
      private_textures* reused = pool->back();
      pool->pop_back();
      return reused;
    }
  }
  float budget_mb = 1024;
  int autotile = 0;
  shared->getattribute("max_memory_MB", budget_mb);
  shared->getattribute("autotile", autotile);
  int stochastic = 0;
  shared->getattribute("stochastic", stochastic);
  auto* made = new private_textures;
  made->system = OIIO::TextureSystem::create(false);
  made->system->attribute("max_memory_MB", std::max(64.0f, budget_mb / std::max(1u, std::thread::hardware_concurrency())));
  made->system->attribute("autotile", autotile);
  made->system->attribute("stochastic", stochastic);
  return made;
}

thread_lookup for_this_thread(const texture_binding& texture) {
  thread_local thread_textures local;
  if (!local.textures) {
    local.textures = acquire_private_textures(texture.system);
    local.perthread = local.textures->system->get_perthread_info();  // this thread's, in that system
  }
  private_textures& own = *local.textures;
  auto found = own.handles.find(texture.handle);
  if (found == own.handles.end())
    found = own.handles.emplace(texture.handle, own.system->get_texture_handle(texture.system->filename_from_handle(texture.handle))).first;
  return {own.system, found->second, local.perthread};
}
}  // namespace

// One TextureSystem lookup of `channels` channels from `first`, at uv with its footprint; optionally
// with the derivatives with respect to (s, t) in OIIO's orientation (t down).
static bool filtered_lookup(const texture_binding& texture, glm::vec2 uv, const texture_footprint& footprint, int first,
                            int channels, float* result, float* ds = nullptr, float* dt = nullptr) {
  glm::vec2 st = apply_uv_transform(texture.transform, uv);
  // The UV transform is linear, so the footprint goes through its linear part.
  glm::vec2 dx = apply_uv_transform(texture.transform, uv + footprint.duv_dx) - st;
  glm::vec2 dy = apply_uv_transform(texture.transform, uv + footprint.duv_dy) - st;
  OIIO::TextureOpt options;
  options.swrap = oiio_wrap(texture.wrap_u);
  options.twrap = oiio_wrap(texture.wrap_v);
  // The same kernel as the unfiltered path. Closest is OIIO's nearest texel in each MIP level the
  // footprint picks: crisp up close, and still filtered (no aliasing) far away.
  options.interpmode = texture.interpolation == texture_interpolation::closest ? OIIO::TextureOpt::InterpClosest
                                                                              : OIIO::TextureOpt::InterpBilinear;
  options.firstchannel = first;
  options.fill = 1;
  options.rnd = footprint.level_sample;
  thread_lookup local = for_this_thread(texture);
  // OIIO's t runs down the image; Relief's v runs up.
  return local.system->texture(local.handle, local.perthread, options, st.x, 1 - st.y, dx.x, -dx.y, dy.x, -dy.y, channels,
                                 result, ds, dt);
}

// KHR_texture_transform, given in glTF UV space, as the uv_transform that gives the same texel for
// Relief's flipped UVs. glTF maps a UV x (v down) to  t(x) = O + R S x,  S = diag(sx, sy),
//   R = [cos r, sin r; -sin r, cos r]
// (the matrix Blender, Babylon.js and the TextureTransformTest sample agree on; the GLSL listing in
// the extension's README has the sign of sin flipped, see KhronosGroup/glTF issue #1563).
// Relief stores y = F(x) = D x + e with D = diag(1, -1), e = (0, 1) (F is its own inverse) and reads
// the texel that glTF calls F(a(y)), so it needs a = F t F:
//   a(y) = D R S D y + D R S e + D O + e = (D R D) S y + (D R S e + D O + e)   (S, D commute).
// D R D = [cos r, -sin r; sin r, cos r] is apply_uv_transform's rotation by +r, and
// D R S e = D (sy sin r, sy cos r), so:  scale' = (sx, sy), rotation' = r (in degrees),
//   offset' = (ox + sy sin r, 1 - oy - sy cos r).  Exact: apply_uv_transform is also scale, rotate, offset.
uv_transform khr_texture_transform(glm::dvec2 offset, double rotation, glm::dvec2 scale) {
  uv_transform out;
  out.scale = glm::vec2(scale);
  out.rotation = float(glm::degrees(rotation));
  out.offset = {float(offset.x + scale.y * std::sin(rotation)),
                float(1 - offset.y - scale.y * std::cos(rotation))};
  return out;
}

glm::vec4 lookup_texture(const texture_binding& texture, glm::vec2 uv, const texture_footprint& footprint) {
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = glm::vec2(0);
  if (texture.handle) {
    float rgba[4] = {0, 0, 0, 1};
    if (!filtered_lookup(texture, uv, footprint, 0, std::min(texture.channels, 4), rgba))
      return glm::vec4(1, 0, 1, 1);  // a loud magenta: the texture vanished after loading
    if (texture.channels == 1) return {rgba[0], rgba[0], rgba[0], 1};
    if (texture.channels == 3) return {rgba[0], rgba[1], rgba[2], 1};
    return {rgba[0], rgba[1], rgba[2], rgba[3]};
  }
  glm::vec2 st = apply_uv_transform(texture.transform, uv);
  if (texture.image) return sample_image(texture, st);
  return glm::vec4(1);
}

glm::mat2 texture_st_jacobian(const texture_binding& texture, glm::vec2 uv) {
  glm::mat2 j = uv_transform_jacobian(texture.transform);
  if (texture.wrap_u != texture_wrap::mirror && texture.wrap_v != texture_wrap::mirror) return j;
  const glm::vec2 st = apply_uv_transform(texture.transform, uv);
  // Odd repeats of a mirror wrap read the image backwards (wrap_index; OIIO alike); v runs up, the
  // image's rows down, so the repeats of t are counted from the top (1 - t).
  auto odd = [](float x) { return std::isfinite(x) && std::fmod(std::abs(std::floor(x)), 2.0f) == 1.0f; };
  if (texture.wrap_u == texture_wrap::mirror && odd(st.x)) j[0][0] = -j[0][0], j[1][0] = -j[1][0];
  if (texture.wrap_v == texture_wrap::mirror && odd(1 - st.y)) j[0][1] = -j[0][1], j[1][1] = -j[1][1];
  return j;
}

texture_gradient lookup_texture_gradient(const texture_binding& texture, glm::vec2 uv, const texture_footprint& footprint,
                                         int channel) {
  texture_gradient g;
  if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = glm::vec2(0);
  glm::vec2 st = apply_uv_transform(texture.transform, uv);
  // The transform's linear part maps uv offsets to st offsets: d/duv = J^T d/dst.
  glm::vec2 ju = apply_uv_transform(texture.transform, uv + glm::vec2(1, 0)) - st;
  glm::vec2 jv = apply_uv_transform(texture.transform, uv + glm::vec2(0, 1)) - st;
  glm::vec2 d_dst(0);
  if (texture.handle) {
    // Grey files hold R = G = B in one channel; files without alpha are opaque.
    if (texture.channels == 1 && channel < 3) channel = 0;
    if (channel >= texture.channels) {
      g.value = 1;
      return g;
    }
    float value = 0, ds = 0, dt = 0;
    if (!filtered_lookup(texture, uv, footprint, channel, 1, &value, &ds, &dt)) return g;
    g.value = value;
    // Nearest texels are piecewise constant: no gradient (OIIO's closest lookups still return one).
    if (texture.interpolation == texture_interpolation::closest) return g;
    d_dst = {ds, -dt};  // OIIO's t runs down
  } else if (texture.image && texture.interpolation == texture_interpolation::closest) {
    g.value = sample_image(texture, st)[channel];  // piecewise constant: no gradient
    return g;
  } else if (texture.image) {
    const texture_image& image = *texture.image;
    float hu = 0.5f / image.width, hv = 0.5f / image.height;
    auto at = [&](glm::vec2 p) { return sample_bilinear(image, p, texture.wrap_u, texture.wrap_v)[channel]; };
    g.value = at(st);
    d_dst = {(at(st + glm::vec2(hu, 0)) - at(st - glm::vec2(hu, 0))) / (2 * hu),
             (at(st + glm::vec2(0, hv)) - at(st - glm::vec2(0, hv))) / (2 * hv)};
  } else {
    g.value = 1;
    return g;
  }
  g.d_duv = {glm::dot(d_dst, ju), glm::dot(d_dst, jv)};
  return g;
}

float srgb_to_linear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace relief
