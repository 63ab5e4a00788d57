#include "tsattitude/spot/spot_finder.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace tsattitude::spot {

namespace {

constexpr int kTile = 32;  // tile side of the candidate pass
constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kInvSqrt2Pi = 0.39894228040143267794;

// Column maxima of one band of rows: colmax[u] = max over rows of row[u].
void maxInto(std::uint8_t* colmax, const std::uint8_t* row, int width) {
  int u = 0;
#if defined(__SSE2__)
  for (; u + 64 <= width; u += 64) {
    for (int k = 0; k < 64; k += 16) {
      __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(colmax + u + k));
      __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + u + k));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(colmax + u + k), _mm_max_epu8(a, b));
    }
  }
  for (; u + 16 <= width; u += 16) {
    __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(colmax + u));
    __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + u));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(colmax + u), _mm_max_epu8(a, b));
  }
#endif
  for (; u < width; ++u) colmax[u] = std::max(colmax[u], row[u]);
}

void maxInto(std::uint16_t* colmax, const std::uint16_t* row, int width) {
  int u = 0;
#if defined(__SSE2__)
  // Unsigned 16-bit maximum in SSE2: max(a, b) = b + saturating(a − b).
  for (; u + 32 <= width; u += 32) {
    for (int k = 0; k < 32; k += 8) {
      __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(colmax + u + k));
      __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + u + k));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(colmax + u + k), _mm_add_epi16(b, _mm_subs_epu16(a, b)));
    }
  }
  for (; u + 8 <= width; u += 8) {
    __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(colmax + u));
    __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + u));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(colmax + u), _mm_add_epi16(b, _mm_subs_epu16(a, b)));
  }
#endif
  for (; u < width; ++u) colmax[u] = std::max(colmax[u], row[u]);
}

std::uint16_t reduceMax(const std::uint8_t* p, int n) {
#if defined(__SSE2__)
  if (n == kTile) {
    __m128i m = _mm_max_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)),
                             _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16)));
    m = _mm_max_epu8(m, _mm_srli_si128(m, 8));
    m = _mm_max_epu8(m, _mm_srli_si128(m, 4));
    m = _mm_max_epu8(m, _mm_srli_si128(m, 2));
    m = _mm_max_epu8(m, _mm_srli_si128(m, 1));
    return static_cast<std::uint16_t>(_mm_cvtsi128_si32(m) & 0xff);
  }
#endif
  std::uint8_t m = 0;
  for (int i = 0; i < n; ++i) m = std::max(m, p[i]);
  return m;
}

std::uint16_t reduceMax(const std::uint16_t* p, int n) {
  std::uint16_t m = 0;
  for (int i = 0; i < n; ++i) m = std::max(m, p[i]);
  return m;
}

template <typename T>
const T* rowOf(const ImageView& view, int v) {
  return reinterpret_cast<const T*>(view.data + static_cast<std::size_t>(v) * view.stride_bytes);
}

double normalCdf(double x) { return 0.5 * std::erfc(-x * kInvSqrt2); }
double normalPdf(double x) { return kInvSqrt2Pi * std::exp(-0.5 * x * x); }

// Solves the symmetric positive definite n×n system a·x = b in place (Cholesky); false if not positive definite.
template <int N>
bool choleskySolve(double (&a)[N][N], double (&b)[N]) {
  for (int j = 0; j < N; ++j) {
    double d = a[j][j];
    for (int k = 0; k < j; ++k) d -= a[j][k] * a[j][k];
    if (!(d > 0)) return false;
    d = std::sqrt(d);
    a[j][j] = d;
    for (int i = j + 1; i < N; ++i) {
      double s = a[i][j];
      for (int k = 0; k < j; ++k) s -= a[i][k] * a[j][k];
      a[i][j] = s / d;
    }
  }
  for (int i = 0; i < N; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= a[i][k] * b[k];
    b[i] = s / a[i][i];
  }
  for (int i = N - 1; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < N; ++k) s -= a[k][i] * b[k];
    b[i] = s / a[i][i];
  }
  return true;
}

}  // namespace

std::string spotFlagsText(std::uint32_t flags) {
  std::string text;
  auto add = [&](std::uint32_t bit, const char* word) {
    if ((flags & bit) == 0) return;
    if (!text.empty()) text += '|';
    text += word;
  };
  add(kSpotSaturated, "saturated");
  add(kSpotAmbiguous, "ambiguous");
  add(kSpotNoSpot, "no_spot");
  add(kSpotEdge, "edge");
  return text;
}

std::string SpotResult::flagsText() const { return spotFlagsText(flags); }

SpotFinder::SpotFinder(const SpotFinderConfig& config) : config_(config) {
  config_.max_radius_px = std::max(config_.max_radius_px, 3);
  config_.roi_radius_px = std::max(config_.roi_radius_px, 4);
  config_.min_area_px = std::max(config_.min_area_px, 1);
  int window = 2 * config_.max_radius_px + 1;
  mask_.resize(static_cast<std::size_t>(window) * window);
  stack_.resize(static_cast<std::size_t>(window) * window);
  std::size_t edges = static_cast<std::size_t>(window) + 1;
  for (auto* v : {&fit_ex_, &fit_ey_, &fit_dex_, &fit_dey_, &fit_dsx_, &fit_dsy_}) v->resize(edges);
  samples_.resize(4096);
  ensureCapacity(std::max(config_.max_width, 1), std::max(config_.max_height, 1));
}

void SpotFinder::ensureCapacity(int width, int height) {
  std::size_t tiles = static_cast<std::size_t>((width + kTile - 1) / kTile) * ((height + kTile - 1) / kTile);
  if (colmax_.size() < static_cast<std::size_t>(width) * 2) colmax_.resize(static_cast<std::size_t>(width) * 2);
  if (tile_max_.size() < tiles) {
    tile_max_.resize(tiles);
    tile_label_.resize(tiles);
    hot_tiles_.resize(tiles);
    union_parent_.resize(tiles);
    blobs_.resize(tiles);
  }
}

SpotResult SpotFinder::find(const ImageView& image) {
  if (checkImageView(image) != nullptr) {
    SpotResult r;
    r.flags = kSpotNoSpot;
    has_last_ = false;
    return r;
  }
  ensureCapacity(image.width, image.height);
  SpotResult r;
  bool have = false;
  if (config_.track && has_last_) {
    r = findRoi(image);
    have = (r.flags & kSpotNoSpot) == 0;
  }
  if (!have) r = findFull(image);
  has_last_ = config_.track && r.valid();
  if (has_last_) {
    last_u_ = r.u_px;
    last_v_ = r.v_px;
  }
  return r;
}

SpotResult SpotFinder::findFull(const ImageView& image) {
  Stats stats = estimateBackground(image, 2048);
  return search(image, 0, 0, image, stats);
}

SpotResult SpotFinder::findRoi(const ImageView& image) {
  int rr = config_.roi_radius_px;
  int u0 = std::clamp(static_cast<int>(std::lround(last_u_)) - rr, 0, std::max(image.width - 2 * rr, 0));
  int v0 = std::clamp(static_cast<int>(std::lround(last_v_)) - rr, 0, std::max(image.height - 2 * rr, 0));
  int w = std::min(2 * rr, image.width - u0);
  int h = std::min(2 * rr, image.height - v0);
  SpotResult lost;
  lost.flags = kSpotNoSpot;
  if (w == image.width && h == image.height) return lost;  // the ROI would be the frame: search it as such
  ImageView roi = image.crop(u0, v0, w, h);
  Stats stats = estimateBackground(roi, -1);
  SpotResult r = search(image, u0, v0, roi, stats);
  if ((r.flags & kSpotNoSpot) != 0) return lost;
  // The brightest pixel on the ROI's side (and not on the frame's): the spot may lie outside, look again.
  bool side = (r.peak_u_px == u0 && u0 > 0) || (r.peak_u_px == u0 + w - 1 && u0 + w < image.width) ||
              (r.peak_v_px == v0 && v0 > 0) || (r.peak_v_px == v0 + h - 1 && v0 + h < image.height);
  if (side) return lost;
  r.tracked = true;
  return r;
}

// Background and noise: a grid of samples over the view (target_samples > 0), or its outer two-pixel frame
// (target_samples < 0, for a tracking ROI whose centre holds the spot). Median, MAD, then mean and standard
// deviation within ±5 robust σ (at least ±5 DN so that quantised noise is not cut).
SpotFinder::Stats SpotFinder::estimateBackground(const ImageView& view, int target_samples) {
  std::size_t n = 0;
  const std::size_t cap = samples_.size() / 2;
  auto take = [&](int u, int v) {
    if (n < cap) samples_[n++] = static_cast<std::uint16_t>(view.at(u, v));
  };
  if (target_samples > 0) {
    double aspect = static_cast<double>(view.height) / view.width;
    int rows = std::clamp(static_cast<int>(std::sqrt(target_samples * aspect)), 1, view.height);
    int cols = std::clamp(target_samples / rows, 1, view.width);
    double du = static_cast<double>(view.width) / cols;
    double dv = static_cast<double>(view.height) / rows;
    for (int j = 0; j < rows; ++j) {
      int v = static_cast<int>((j + 0.5) * dv);
      for (int i = 0; i < cols; ++i) take(static_cast<int>((i + 0.5) * du), v);
    }
  } else {
    for (int v : {0, 1, view.height - 2, view.height - 1}) {
      if (v < 0 || v >= view.height) continue;
      for (int u = (v & 1); u < view.width; u += 2) take(u, v);
    }
    for (int u : {0, 1, view.width - 2, view.width - 1}) {
      if (u < 0 || u >= view.width) continue;
      for (int v = 2 + (u & 1); v < view.height - 2; v += 2) take(u, v);
    }
  }
  Stats stats;
  if (n == 0) return stats;
  std::uint16_t* s = samples_.data();
  std::nth_element(s, s + n / 2, s + n);
  const int median = s[n / 2];
  std::uint16_t* d = s + cap;
  for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<std::uint16_t>(std::abs(static_cast<int>(s[i]) - median));
  std::nth_element(d, d + n / 2, d + n);
  const double half = 5.0 * std::max(1.4826 * d[n / 2], 1.0);
  double sum = 0, sum2 = 0;
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double x = s[i] - median;
    if (std::abs(x) <= half) {
      sum += x;
      sum2 += x * x;
      ++m;
    }
  }
  double mean = sum / static_cast<double>(m);
  double var = m > 1 ? (sum2 - sum * mean) / static_cast<double>(m - 1) : 0.0;
  stats.background = median + mean;
  stats.noise = std::max(std::sqrt(std::max(var, 0.0)), config_.min_noise_dn);
  return stats;
}

void SpotFinder::tileMaxima(const ImageView& view) {
  tiles_x_ = (view.width + kTile - 1) / kTile;
  tiles_y_ = (view.height + kTile - 1) / kTile;
  auto pass = [&](auto* colmax) {
    using T = std::remove_pointer_t<decltype(colmax)>;
    for (int ty = 0; ty < tiles_y_; ++ty) {
      int v_begin = ty * kTile;
      int v_end = std::min(view.height, v_begin + kTile);
      std::memcpy(colmax, rowOf<T>(view, v_begin), static_cast<std::size_t>(view.width) * sizeof(T));
      for (int v = v_begin + 1; v < v_end; ++v) maxInto(colmax, rowOf<T>(view, v), view.width);
      std::uint16_t* out = tile_max_.data() + static_cast<std::size_t>(ty) * tiles_x_;
      for (int tx = 0; tx < tiles_x_; ++tx) {
        int u_begin = tx * kTile;
        out[tx] = reduceMax(colmax + u_begin, std::min(kTile, view.width - u_begin));
      }
    }
  };
  if (view.format == PixelFormat::kMono8) {
    pass(colmax_.data());
  } else {
    pass(reinterpret_cast<std::uint16_t*>(colmax_.data()));
  }
}

SpotResult SpotFinder::search(const ImageView& image, int u0, int v0, const ImageView& view, const Stats& stats) {
  const double detect = stats.background + std::max(config_.detect_sigma * stats.noise, config_.min_detect_dn);
  SpotResult none;
  none.flags = kSpotNoSpot;
  none.background_dn = stats.background;
  none.noise_dn = stats.noise;

  tileMaxima(view);
  const int tiles = tiles_x_ * tiles_y_;
  int hot = 0;
  for (int t = 0; t < tiles; ++t) {
    if (tile_max_[t] >= detect) {
      tile_label_[t] = hot;
      hot_tiles_[hot] = t;
      union_parent_[hot] = hot;
      ++hot;
    } else {
      tile_label_[t] = -1;
    }
  }
  if (hot == 0) return none;

  // 8-connected blobs of hot tiles (union-find over hot tile indices).
  auto root = [&](int i) {
    while (union_parent_[i] != i) {
      union_parent_[i] = union_parent_[union_parent_[i]];
      i = union_parent_[i];
    }
    return i;
  };
  for (int i = 0; i < hot; ++i) {
    int t = hot_tiles_[i];
    int tx = t % tiles_x_, ty = t / tiles_x_;
    const int nbr[4][2] = {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
    for (const auto& d : nbr) {
      int nx = tx + d[0], ny = ty + d[1];
      if (nx < 0 || ny < 0 || nx >= tiles_x_) continue;
      int j = tile_label_[ny * tiles_x_ + nx];
      if (j < 0) continue;
      int a = root(i), b = root(j);
      if (a != b) union_parent_[std::max(a, b)] = std::min(a, b);
    }
  }
  // Blob records indexed by root hot index; scan each hot tile's pixels once.
  for (int i = 0; i < hot; ++i) {
    if (root(i) == i) blobs_[i] = Blob{};
  }
  for (int i = 0; i < hot; ++i) {
    Blob& blob = blobs_[root(i)];
    int t = hot_tiles_[i];
    int tu = (t % tiles_x_) * kTile, tv = (t / tiles_x_) * kTile;
    int tu1 = std::min(view.width, tu + kTile), tv1 = std::min(view.height, tv + kTile);
    for (int v = tv; v < tv1; ++v) {
      for (int u = tu; u < tu1; ++u) {
        std::uint32_t x = view.at(u, v);
        if (x >= detect) {
          ++blob.area;
          if (x > blob.peak) {
            blob.peak = x;
            blob.peak_u = u;
            blob.peak_v = v;
          }
        }
      }
    }
  }
  int best = -1, count = 0;
  for (int i = 0; i < hot; ++i) {
    if (root(i) != i || blobs_[i].area < config_.min_area_px) continue;
    ++count;
    if (best < 0 || blobs_[i].peak > blobs_[best].peak ||
        (blobs_[i].peak == blobs_[best].peak && blobs_[i].area > blobs_[best].area)) {
      best = i;
    }
  }
  if (best < 0) return none;
  Bounds view_bounds{u0, v0, u0 + view.width, v0 + view.height};
  SpotResult r = measure(image, u0 + blobs_[best].peak_u, v0 + blobs_[best].peak_v, stats, view_bounds,
                         blobs_[best].area);
  if (count > 1) {
    r.flags |= kSpotAmbiguous;
    r.u_px = r.v_px = r.sigma_u_px = r.sigma_v_px = SpotResult::kNaN;
  }
  return r;
}

// `view` bounds the searched region and `detected_px` is the number of pixels above the detection level that the
// search found in the spot's blob: more than the spot's own component holds there means another spot in the blob.
SpotResult SpotFinder::measure(const ImageView& image, int peak_u, int peak_v, const Stats& stats,
                               const Bounds& view, int detected_px) {
  const double detect = stats.background + std::max(config_.detect_sigma * stats.noise, config_.min_detect_dn);
  const double centroid_level = stats.background + config_.centroid_sigma * stats.noise;
  const std::uint32_t saturation =
      config_.saturation_dn > 0 ? std::min(config_.saturation_dn, image.saturationLevel()) : image.saturationLevel();
  const int radius = config_.max_radius_px;

  SpotResult r;
  r.noise_dn = stats.noise;
  r.background_dn = stats.background;

  int wu0 = 0, wv0 = 0, ww = 0, wh = 0;
  auto setWindow = [&](int pu, int pv) {
    wu0 = std::max(0, pu - radius);
    wv0 = std::max(0, pv - radius);
    ww = std::min(image.width - 1, pu + radius) - wu0 + 1;
    wh = std::min(image.height - 1, pv + radius) - wv0 + 1;
  };
  // 8-connected component above `level` from (pu, pv), marking `bit` in mask_. Returns its pixel count and
  // reports its brightest pixel, bounding box and whether it reaches the window's side.
  struct Fill {
    int count = 0;
    std::uint32_t peak = 0;
    int peak_u = 0, peak_v = 0;
    int u_min = 0, u_max = 0, v_min = 0, v_max = 0;
    bool window_side = false;  // reaches a window side that is not the image border
    bool image_border = false;
    int saturated = 0;
    int in_view = 0;  // pixels inside the searched region
  };
  auto fill = [&](int pu, int pv, double level, std::uint8_t bit) {
    Fill f;
    f.u_min = f.u_max = pu;
    f.v_min = f.v_max = pv;
    int top = 0;
    std::size_t start = static_cast<std::size_t>(pv - wv0) * ww + (pu - wu0);
    mask_[start] |= bit;
    stack_[top++] = static_cast<int>(start);
    while (top > 0) {
      int idx = stack_[--top];
      int u = wu0 + idx % ww, v = wv0 + idx / ww;
      std::uint32_t x = image.at(u, v);
      ++f.count;
      if (u >= view.u0 && u < view.u1 && v >= view.v0 && v < view.v1) ++f.in_view;
      if (x >= saturation) ++f.saturated;
      if (x > f.peak) {
        f.peak = x;
        f.peak_u = u;
        f.peak_v = v;
      }
      f.u_min = std::min(f.u_min, u);
      f.u_max = std::max(f.u_max, u);
      f.v_min = std::min(f.v_min, v);
      f.v_max = std::max(f.v_max, v);
      if (u == 0 || v == 0 || u == image.width - 1 || v == image.height - 1) f.image_border = true;
      if ((u == wu0 && wu0 > 0) || (u == wu0 + ww - 1 && wu0 + ww < image.width) || (v == wv0 && wv0 > 0) ||
          (v == wv0 + wh - 1 && wv0 + wh < image.height)) {
        f.window_side = true;
      }
      for (int dv = -1; dv <= 1; ++dv) {
        int nv = v + dv;
        if (nv < wv0 || nv >= wv0 + wh) continue;
        for (int du = -1; du <= 1; ++du) {
          int nu = u + du;
          if ((du == 0 && dv == 0) || nu < wu0 || nu >= wu0 + ww) continue;
          std::size_t n = static_cast<std::size_t>(nv - wv0) * ww + (nu - wu0);
          if ((mask_[n] & bit) != 0 || image.at(nu, nv) < level) continue;
          mask_[n] |= bit;
          stack_[top++] = static_cast<int>(n);
        }
      }
    }
    return f;
  };

  // The detection-level component; re-centre once on its brightest pixel (the start may be on its flank).
  Fill det;
  for (int attempt = 0; attempt < 2; ++attempt) {
    setWindow(peak_u, peak_v);
    std::fill(mask_.begin(), mask_.begin() + static_cast<std::ptrdiff_t>(ww) * wh, 0);
    det = fill(peak_u, peak_v, detect, 1);
    if (det.peak_u == peak_u && det.peak_v == peak_v) break;
    peak_u = det.peak_u;
    peak_v = det.peak_v;
  }
  r.peak_u_px = peak_u;
  r.peak_v_px = peak_v;
  r.peak = det.peak;
  r.snr = (det.peak - stats.background) / stats.noise;

  // Pixels above the detection level in the blob but outside the component: a second spot (a hot pixel or two,
  // fewer than min_area_px, is not one).
  if (detected_px - det.in_view >= config_.min_area_px) r.flags |= kSpotAmbiguous;

  Fill cen = fill(peak_u, peak_v, centroid_level, 2);
  r.area_px = cen.count;
  r.saturated_px = cen.saturated;
  if (cen.saturated > 0) r.flags |= kSpotSaturated;
  if (cen.image_border) r.flags |= kSpotEdge;
  if (cen.window_side || det.window_side) r.flags |= kSpotAmbiguous;  // larger than the window, or merged

  // Local background: mean of a ring three pixels outside the component's box, without spot-level pixels.
  int ring = std::min(radius, std::max({peak_u - cen.u_min, cen.u_max - peak_u, peak_v - cen.v_min,
                                        cen.v_max - peak_v}) + 3);
  double ring_sum = 0;
  int ring_n = 0;
  for (int j = -ring; j <= ring; ++j) {
    int v = peak_v + j;
    if (v < wv0 || v >= wv0 + wh) continue;
    int step = (j == -ring || j == ring) ? 1 : 2 * ring;
    for (int i = -ring; i <= ring; i += step) {
      int u = peak_u + i;
      if (u < wu0 || u >= wu0 + ww) continue;
      std::uint32_t x = image.at(u, v);
      if (x >= centroid_level || (mask_[static_cast<std::size_t>(v - wv0) * ww + (u - wu0)] & 2) != 0) continue;
      ring_sum += x;
      ++ring_n;
    }
  }
  const double background = ring_n >= 8 ? ring_sum / ring_n : stats.background;
  r.background_dn = background;
  r.snr = (det.peak - background) / stats.noise;

  // Thresholded, background-subtracted centre of gravity over the centroid-level component.
  double s = 0, su = 0, sv = 0, suu = 0, svv = 0;
  for (int j = 0; j < wh; ++j) {
    for (int i = 0; i < ww; ++i) {
      if ((mask_[static_cast<std::size_t>(j) * ww + i] & 2) == 0) continue;
      double w = std::max(static_cast<double>(image.at(wu0 + i, wv0 + j)) - background, 0.0);
      double x = i + wu0 - peak_u, y = j + wv0 - peak_v;
      s += w;
      su += w * x;
      sv += w * y;
      suu += w * x * x;
      svv += w * y * y;
    }
  }
  r.sum = s;
  if (!(s > 0)) {
    r.flags |= kSpotNoSpot;
    return r;
  }
  double du = su / s, dv = sv / s;
  r.u_px = peak_u + du;
  r.v_px = peak_v + dv;
  r.spot_sigma_px = std::sqrt(std::max(0.5 * (suu / s - du * du + svv / s - dv * dv), 0.0));
  // Its 1σ: var(u) = Σ var_i (u_i − u)² / S², var_i = noise² + K·signal_i.
  double vu = 0, vv = 0;
  const double noise2 = stats.noise * stats.noise;
  for (int j = 0; j < wh; ++j) {
    for (int i = 0; i < ww; ++i) {
      if ((mask_[static_cast<std::size_t>(j) * ww + i] & 2) == 0) continue;
      double w = std::max(static_cast<double>(image.at(wu0 + i, wv0 + j)) - background, 0.0);
      double var = noise2 + config_.gain_dn_per_e * w;
      double x = i + wu0 - r.u_px, y = j + wv0 - r.v_px;
      vu += var * x * x;
      vv += var * y * y;
    }
  }
  r.sigma_u_px = std::sqrt(vu) / s;
  r.sigma_v_px = std::sqrt(vv) / s;

  if (r.flags == 0 && config_.refine) refine(image, r, stats.noise);
  if (r.flags != 0) r.u_px = r.v_px = r.sigma_u_px = r.sigma_v_px = SpotResult::kNaN;
  return r;
}

// Gauss–Newton fit of m = B + A·ex(u)·ey(v), ex(i) the integral of a normal density of σ over pixel column i,
// weighted by 1/(noise² + K·(m − B)). Parameters p = (u, v, σ, A, B).
bool SpotFinder::refine(const ImageView& image, SpotResult& r, double noise) {
  double sigma0 = std::max(r.spot_sigma_px, 0.5);
  int rf = std::clamp(static_cast<int>(std::ceil(3.0 * sigma0 + 1.0)), 3, config_.max_radius_px);
  int cu = static_cast<int>(std::lround(r.u_px)), cv = static_cast<int>(std::lround(r.v_px));
  int u0 = std::max(0, cu - rf), u1 = std::min(image.width - 1, cu + rf);
  int v0 = std::max(0, cv - rf), v1 = std::min(image.height - 1, cv + rf);
  int nu = u1 - u0 + 1, nv = v1 - v0 + 1;
  if (nu < 5 || nv < 5) return false;
  double p[5] = {r.u_px, r.v_px, sigma0 * 1.1, r.sum, r.background_dn};
  const double noise2 = noise * noise;
  const double gain = config_.gain_dn_per_e;
  double* ex = fit_ex_.data();
  double* ey = fit_ey_.data();
  double* dex = fit_dex_.data();
  double* dey = fit_dey_.data();
  double* dsx = fit_dsx_.data();
  double* dsy = fit_dsy_.data();
  // Pixel fractions and their derivatives along one axis, from the cdf and pdf at the pixel edges.
  auto axis = [](double c, double sg, int first, int n, double* e, double* dc, double* ds) {
    double a = (first - 0.5 - c) / sg;
    double cdf_a = normalCdf(a), pdf_a = normalPdf(a);
    for (int k = 0; k < n; ++k) {
      double b = a + 1.0 / sg;
      double cdf_b = normalCdf(b), pdf_b = normalPdf(b);
      e[k] = cdf_b - cdf_a;
      dc[k] = (pdf_a - pdf_b) / sg;
      ds[k] = (pdf_a * a - pdf_b * b) / sg;
      a = b;
      cdf_a = cdf_b;
      pdf_a = pdf_b;
    }
  };
  double h[5][5] = {};
  double chi2 = 0;
  bool converged = false;
  for (int iter = 0; iter < 12; ++iter) {
    axis(p[0], p[2], u0, nu, ex, dex, dsx);
    axis(p[1], p[2], v0, nv, ey, dey, dsy);
    double hh[5][5] = {};
    double g[5] = {};
    chi2 = 0;
    for (int j = 0; j < nv; ++j) {
      const double yj = ey[j], dyj = dey[j], syj = dsy[j];
      for (int i = 0; i < nu; ++i) {
        double shape = ex[i] * yj;
        double signal = p[3] * shape;
        double res = static_cast<double>(image.at(u0 + i, v0 + j)) - p[4] - signal;
        double w = 1.0 / (noise2 + gain * std::max(signal, 0.0));
        double jac[5] = {p[3] * dex[i] * yj, p[3] * ex[i] * dyj, p[3] * (dsx[i] * yj + ex[i] * syj), shape, 1.0};
        for (int a = 0; a < 5; ++a) {
          double wa = w * jac[a];
          g[a] += wa * res;
          for (int b = 0; b <= a; ++b) hh[a][b] += wa * jac[b];
        }
        chi2 += w * res * res;
      }
    }
    for (int a = 0; a < 5; ++a) {
      for (int b = 0; b < a; ++b) hh[b][a] = hh[a][b];
    }
    std::memcpy(h, hh, sizeof(h));
    if (converged) break;  // h now holds the information at the solution
    if (!choleskySolve(hh, g)) return false;
    p[0] += g[0];
    p[1] += g[1];
    p[2] = std::clamp(p[2] + g[2], 0.3, static_cast<double>(rf));
    p[3] += g[3];
    p[4] += g[4];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !(p[3] > 0)) return false;
    if (std::abs(g[0]) < 1e-4 && std::abs(g[1]) < 1e-4) converged = true;
  }
  if (!converged) return false;
  if (std::abs(p[0] - r.u_px) > 1.0 || std::abs(p[1] - r.v_px) > 1.0) return false;
  // Covariance of (u, v): the (u, v) block of h⁻¹, by solving h·x = e_u and h·x = e_v.
  double eu[5] = {1, 0, 0, 0, 0}, ev[5] = {0, 1, 0, 0, 0};
  double h1[5][5], h2[5][5];
  std::memcpy(h1, h, sizeof(h));
  std::memcpy(h2, h, sizeof(h));
  if (!choleskySolve(h1, eu) || !choleskySolve(h2, ev)) return false;
  double scale = 1.0;
  int dof = nu * nv - 5;
  if (gain <= 0 && dof > 0) scale = std::max(1.0, chi2 / dof);  // unknown gain: let the residuals speak
  r.u_px = p[0];
  r.v_px = p[1];
  r.sigma_u_px = std::sqrt(eu[0] * scale);
  r.sigma_v_px = std::sqrt(ev[1] * scale);
  r.spot_sigma_px = p[2];
  r.background_dn = p[4];
  r.refined = true;
  return true;
}

}  // namespace tsattitude::spot
