#include "image_diff.h"

#include "flip.h"

#include "film.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <system_error>

namespace relief {

namespace {

namespace fs = std::filesystem;
using OIIO::ImageBuf;
namespace IBA = OIIO::ImageBufAlgo;

// Guards the denominator of relmse so black reference pixels do not blow up.
constexpr double relmse_epsilon = 1e-2;

ImageBuf read_image(const std::string& path) {
  if (path.empty()) throw image_error("an image path is empty");  // OpenImageIO reads "" as an empty image
  require_not_a_folder(path);
  ImageBuf buf(path);
  // force=true reads everything now as float, so later errors are ours, not lazy I/O.
  if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT) || buf.has_error()) {
    std::string why = buf.geterror();
    throw image_error("cannot read image '" + path + "': " + (why.empty() ? "unknown error" : why));
  }
  return buf;
}

// Picks the requested channels by name, in the requested order.
ImageBuf select_channels(const ImageBuf& src, const std::string& path,
                         const std::vector<std::string>& names) {
  std::vector<int> order;
  for (const std::string& name : names) {
    int index = src.spec().channelindex(name);
    if (index < 0) {
      std::string have;
      for (const std::string& c : src.spec().channelnames) have += (have.empty() ? "" : ",") + c;
      throw image_error("image '" + path + "' has no channel '" + name + "' (it has " + have + ")");
    }
    order.push_back(index);
  }
  ImageBuf out = IBA::channels(src, int(order.size()), order);
  if (out.has_error()) throw image_error("selecting channels of '" + path + "': " + out.geterror());
  return out;
}

std::vector<float> float_pixels(const ImageBuf& buf) {
  std::vector<float> pixels(size_t(buf.spec().image_pixels()) * size_t(buf.nchannels()));
  buf.get_pixels(buf.roi(), OIIO::TypeDesc::FLOAT, pixels.data());
  return pixels;
}

long nonfinite_count(const IBA::PixelStats& stats) {
  long n = 0;
  for (size_t c = 0; c < stats.nancount.size(); ++c) n += long(stats.nancount[c] + stats.infcount[c]);
  return n;
}

// Mean over all finite values; per-channel averages are weighted by their
// finite counts so a channel full of NaN does not drag the mean towards 0.
double finite_mean(const IBA::PixelStats& stats) {
  double sum = 0, count = 0;
  for (size_t c = 0; c < stats.avg.size(); ++c) {
    sum += double(stats.avg[c]) * double(stats.finitecount[c]);
    count += double(stats.finitecount[c]);
  }
  return count > 0 ? sum / count : 0;
}

// Averages n x n blocks (partial blocks at the right and bottom edges average what they hold).
ImageBuf box_downsample(const ImageBuf& image, int n) {
  const OIIO::ImageSpec& spec = image.spec();
  int w = (spec.width + n - 1) / n, h = (spec.height + n - 1) / n, channels = spec.nchannels;
  std::vector<float> in(size_t(spec.width) * spec.height * channels);
  image.get_pixels(image.roi(), OIIO::TypeDesc::FLOAT, in.data());
  std::vector<double> sum(size_t(w) * h * channels, 0.0);
  std::vector<int> count(size_t(w) * h, 0);
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) {
      size_t block = size_t(y / n) * w + x / n;
      ++count[block];
      for (int c = 0; c < channels; ++c) sum[block * channels + c] += in[(size_t(y) * spec.width + x) * channels + c];
    }
  OIIO::ImageSpec out_spec(w, h, channels, OIIO::TypeDesc::FLOAT);
  out_spec.channelnames = spec.channelnames;
  ImageBuf out(out_spec);
  std::vector<float> pixels(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) pixels[i] = float(sum[i] / count[i / channels]);
  out.set_pixels(out.roi(), OIIO::TypeDesc::FLOAT, pixels.data());
  return out;
}

// Never leaves a truncated file under the final name (write_image_file).
void write_diff_image(const ImageBuf& diff, const std::string& path) {
  try {
    write_image_file(path, diff.spec(), diff.localpixels(), OIIO::TypeDesc::FLOAT);
  } catch (const fs::filesystem_error& e) {
    throw image_error("cannot write diff image '" + path + "': " + e.code().message());
  } catch (const std::runtime_error& e) {
    throw image_error(std::string("cannot write diff image: ") + e.what());  // diff's errors exit 2
  }
}

}  // namespace

void require_not_a_folder(const std::string& image_path) {
  std::error_code ec;
  if (fs::is_directory(image_path, ec)) throw image_error(image_path + ": is a folder, not an image file");
}

diff_result diff_images(const std::string& path_a, const std::string& path_b,
                        const diff_options& options) {
  if (options.channels.empty()) throw image_error("no channels to compare");
  if (options.metric == diff_metric::flip && options.channels.size() != 3)
    throw image_error("FLIP compares colours: give three channels (R,G,B)");

  ImageBuf a_file = read_image(path_a), b_file = read_image(path_b);
  // FLIP on 8- or 16-bit files reads them as the sRGB images they are (LDR-FLIP); on float files, as
  // linear radiance (HDR-FLIP). One of each holds values of two kinds: a PNG preview against its EXR
  // differed by 0.28 in the mean, for the same render.
  // The file's own format: read_image converts every buffer to float (and LDR-FLIP never ran).
  auto is_float = [](const ImageBuf& image) {
    const OIIO::TypeDesc::BASETYPE stored = OIIO::TypeDesc::BASETYPE(image.nativespec().format.basetype);
    return stored == OIIO::TypeDesc::FLOAT || stored == OIIO::TypeDesc::HALF || stored == OIIO::TypeDesc::DOUBLE;
  };
  if (is_float(a_file) != is_float(b_file))
    throw image_error("'" + path_a + "' is " + (is_float(a_file) ? "a float (linear) image" : "an integer (sRGB) image") + ", '" +
                      path_b + "' " + (is_float(b_file) ? "a float (linear) one" : "an integer (sRGB) one") +
                      ": compare images of one kind (an EXR with an EXR, a PNG with a PNG)");
  const bool ldr = !is_float(a_file);
  ImageBuf a = select_channels(a_file, path_a, options.channels);
  ImageBuf b = select_channels(b_file, path_b, options.channels);
  OIIO::ImageSpec sa = a.spec();
  const OIIO::ImageSpec sb = b.spec();
  if (sa.width != sb.width || sa.height != sb.height || sa.depth != sb.depth) {
    throw image_error("resolution mismatch: '" + path_a + "' is " + std::to_string(sa.width) + "x" +
                      std::to_string(sa.height) + ", '" + path_b + "' is " +
                      std::to_string(sb.width) + "x" + std::to_string(sb.height));
  }
  // Pixels are compared where they lie in the image: two tiles of one render at other places are
  // other pixels (compared pixel for pixel, a tile and its copy moved elsewhere read as equal).
  if (sa.x != sb.x || sa.y != sb.y || sa.z != sb.z) {
    auto window = [](const OIIO::ImageSpec& s) {
      return std::to_string(s.x) + "," + std::to_string(s.y) + " to " + std::to_string(s.x + s.width) + "," + std::to_string(s.y + s.height);
    };
    throw image_error("data window mismatch: '" + path_a + "' holds pixels " + window(sa) + ", '" + path_b + "' holds " + window(sb));
  }
  if (options.downsample > std::min(sa.width, sa.height))  // a block past a side: one row of pixels or one, said as if many
    throw image_error("--downsample " + std::to_string(options.downsample) + " is larger than the images (" + std::to_string(sa.width) +
                      "x" + std::to_string(sa.height) + ")");
  if (options.downsample > 1) {
    a = box_downsample(a, options.downsample);
    b = box_downsample(b, options.downsample);
    sa = a.spec();
  }

  diff_result r;
  r.width = sa.width;
  r.height = sa.height;
  r.channels = sa.nchannels;

  IBA::PixelStats stats_a = IBA::computePixelStats(a);
  IBA::PixelStats stats_b = IBA::computePixelStats(b);
  r.mean_a = finite_mean(stats_a);
  r.mean_b = finite_mean(stats_b);
  r.nonfinite_a = nonfinite_count(stats_a);
  r.nonfinite_b = nonfinite_count(stats_b);

  // relmse and per-pixel errors need the reference value per element, so loop.
  const std::vector<float> pa = float_pixels(a);
  const std::vector<float> pb = float_pixels(b);
  const size_t nc = size_t(r.channels);
  const size_t npixels = pa.size() / nc;
  const bool per_pixel = options.failpercent >= 0;
  std::vector<float> flip_map;
  if (options.metric == diff_metric::flip) {
    std::vector<glm::vec3> ca(npixels), cb(npixels);
    for (size_t p = 0; p < npixels; ++p)
      for (int c = 0; c < 3; ++c) ca[p][c] = std::isfinite(pa[p * nc + c]) ? pa[p * nc + c] : 0, cb[p][c] = std::isfinite(pb[p * nc + c]) ? pb[p * nc + c] : 0;
    flip_map = ldr ? ldr_flip(cb, ca, r.width, r.height) : hdr_flip(cb, ca, r.width, r.height);
    double sum = 0;
    for (float f : flip_map) sum += f;
    r.flip = npixels ? sum / double(npixels) : 0;
  }
  // Every error figure is over the values finite in both images: a NaN or an Inf fails on its own
  // (counted above), and left in, it read as no difference in one figure and infinite in the next.
  double relmse_sum = 0, squared_sum = 0;
  size_t finite_values = 0;
  for (size_t p = 0; p < npixels; ++p) {
    double pixel_error = 0;
    for (size_t c = 0; c < nc; ++c) {
      double va = pa[p * nc + c], vb = pb[p * nc + c];
      if (!std::isfinite(va) || !std::isfinite(vb)) continue;
      ++finite_values;
      double d = va - vb;
      double rel = d * d / (vb * vb + relmse_epsilon);
      relmse_sum += rel;
      squared_sum += d * d;
      r.max_abs = std::max(r.max_abs, std::fabs(d));
      double e = options.metric == diff_metric::relmse ? rel : std::fabs(d);
      pixel_error = std::max(pixel_error, e);
    }
    if (!flip_map.empty()) pixel_error = flip_map[p];
    r.max_pixel_error = std::max(r.max_pixel_error, pixel_error);
    if (per_pixel) {
      if (options.fail >= 0 && pixel_error > options.fail) ++r.pixels_over_fail;
      if (options.warn >= 0 && pixel_error > options.warn) ++r.pixels_over_warn;
    }
  }
  r.relmse = finite_values ? relmse_sum / double(finite_values) : 0;
  r.rmse = finite_values ? std::sqrt(squared_sum / double(finite_values)) : 0;
  r.metric_value = options.metric == diff_metric::relmse ? r.relmse : options.metric == diff_metric::flip ? r.flip : r.rmse;

  // Every check is made and said, whichever fails first: a hardfail or a NaN used to leave the
  // percentage over the threshold at 0, and the report said "0% over" of an image that was all over.
  if (per_pixel) {
    r.percent_over_fail = npixels ? 100.0 * double(r.pixels_over_fail) / double(npixels) : 0;
    r.percent_over_warn = npixels ? 100.0 * double(r.pixels_over_warn) / double(npixels) : 0;
  }
  auto said = [](auto&&... parts) {
    std::ostringstream o;
    o.precision(6);
    (o << ... << parts);
    return o.str();
  };
  std::vector<std::string> failed, warned;
  if (r.nonfinite_a > 0) failed.push_back(said(r.nonfinite_a, " NaN/Inf value(s) in a"));
  if (r.nonfinite_b > 0) failed.push_back(said(r.nonfinite_b, " NaN/Inf value(s) in b"));
  if (options.hardfail >= 0 && r.max_pixel_error > options.hardfail)
    failed.push_back(said("a pixel differs by ", r.max_pixel_error, ", over hardfail ", options.hardfail));
  if (per_pixel) {
    if (options.fail >= 0 && r.percent_over_fail > options.failpercent)
      failed.push_back(said(r.percent_over_fail, "% of pixels over fail ", options.fail, ", allowed ", options.failpercent, "%"));
    else if (options.warn >= 0 && r.percent_over_warn > options.failpercent)
      warned.push_back(said(r.percent_over_warn, "% of pixels over warn ", options.warn, ", allowed ", options.failpercent, "%"));
  } else {
    if (options.fail >= 0 && r.metric_value > options.fail)
      failed.push_back(said(to_string(options.metric), " ", r.metric_value, " over fail ", options.fail));
    else if (options.warn >= 0 && r.metric_value > options.warn)
      warned.push_back(said(to_string(options.metric), " ", r.metric_value, " over warn ", options.warn));
  }
  r.verdict = !failed.empty() ? diff_verdict::fail : !warned.empty() ? diff_verdict::warn : diff_verdict::pass;
  r.reasons = failed;
  r.reasons.insert(r.reasons.end(), warned.begin(), warned.end());

  if (!options.out.empty() && !flip_map.empty()) {
    // The FLIP map itself, one channel.
    OIIO::ImageSpec spec(r.width, r.height, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"FLIP"};
    ImageBuf map(spec, flip_map.data());
    ImageBuf copy;
    copy.copy(map);
    write_diff_image(copy, options.out);
  } else if (!options.out.empty()) {
    ImageBuf diff = IBA::absdiff(a, b);
    if (diff.has_error()) throw image_error("computing |A-B| for '" + options.out + "': " + diff.geterror());
    write_diff_image(diff, options.out);
  }
  return r;
}

std::string format_diff_report(const diff_result& r, const diff_options& o) {
  std::ostringstream s;
  s.precision(6);
  s << r.width << "x" << r.height << ", " << r.channels << " channel(s):";
  for (const std::string& c : o.channels) s << " " << c;
  s << "\n";
  s << "  rmse " << r.rmse << "  relmse " << r.relmse << "  max |a-b| " << r.max_abs;
  if (o.metric == diff_metric::flip) s << "  mean FLIP " << r.flip;
  s << "\n";
  s << "  mean a " << r.mean_a << "  mean b " << r.mean_b << "\n";
  if (r.nonfinite_a + r.nonfinite_b > 0)
    s << "  NaN/Inf values: " << r.nonfinite_a << " in a, " << r.nonfinite_b << " in b (counts as fail; the figures above leave them out)\n";
  if (o.hardfail >= 0) s << "  largest pixel error " << r.max_pixel_error << ", hard fail > " << o.hardfail << "\n";
  if (o.failpercent >= 0) {
    if (o.fail >= 0)
      s << "  " << r.pixels_over_fail << " pixel(s) (" << r.percent_over_fail << "%) over fail "
        << o.fail << ", allowed " << o.failpercent << "%\n";
    if (o.warn >= 0)
      s << "  " << r.pixels_over_warn << " pixel(s) (" << r.percent_over_warn << "%) over warn "
        << o.warn << ", allowed " << o.failpercent << "%\n";
  } else {
    s << "  " << to_string(o.metric) << " " << r.metric_value;
    if (o.fail >= 0) s << "  fail > " << o.fail;
    if (o.warn >= 0) s << "  warn > " << o.warn;
    s << "\n";
  }
  s << "  verdict: " << to_string(r.verdict);
  for (size_t i = 0; i < r.reasons.size(); ++i) s << (i ? "; " : " (") << r.reasons[i];
  s << (r.reasons.empty() ? "" : ")") << "\n";
  return s.str();
}

diff_metric parse_diff_metric(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return char(std::tolower(ch)); });
  if (lower == "rmse") return diff_metric::rmse;
  if (lower == "relmse") return diff_metric::relmse;
  if (lower == "flip") return diff_metric::flip;
  throw image_error("unknown metric '" + name + "' (expected rmse, relmse or flip)");
}

const char* to_string(diff_metric m) {
  switch (m) {
    case diff_metric::rmse: return "rmse";
    case diff_metric::relmse: return "relmse";
    case diff_metric::flip: return "flip";
  }
  return "?";
}

const char* to_string(diff_verdict v) {
  switch (v) {
    case diff_verdict::pass: return "PASS";
    case diff_verdict::warn: return "WARN";
    case diff_verdict::fail: return "FAIL";
  }
  return "?";
}

}  // namespace relief
