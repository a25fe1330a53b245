#include "flexmap/data/synthetic/ground_texture.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "flexmap/core/error.h"
#include "flexmap/core/random.h"
#include "flexmap/data/synthetic/random_streams.h"

namespace flexmap::data::synthetic {
namespace {

constexpr int kShift = 4;  // fixed-point bits of the OpenCV drawing calls
constexpr double kScale = 1 << kShift;
constexpr int kCell = 16;  // texels per coarse-noise cell

cv::Scalar scalar(const cv::Vec3f& c) { return cv::Scalar(c[0], c[1], c[2]); }

struct Canvas {
  cv::Mat& image;
  double x0, y0, texel;
  cv::Point px(const Eigen::Vector2d& p) const {
    return {static_cast<int>(std::lround(((p.x() - x0) / texel - 0.5) * kScale)),
            static_cast<int>(std::lround(((p.y() - y0) / texel - 0.5) * kScale))};
  }
  // True when the box [lo, hi] (m) comes within `margin` m of the canvas.
  bool near_box(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double margin) const {
    const double w = image.cols * texel, h = image.rows * texel;
    return hi.x() > x0 - margin && lo.x() < x0 + w + margin && hi.y() > y0 - margin && lo.y() < y0 + h + margin;
  }
  bool near(const Eigen::Vector2d& p, double margin) const { return near_box(p, p, margin); }
  bool near_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double margin) const {
    return near_box(a.cwiseMin(b), a.cwiseMax(b), margin);
  }
  bool near_line(const Polyline& line, double margin) const {
    if (line.empty()) return false;
    Eigen::Vector2d lo = line[0], hi = line[0];
    for (const auto& p : line) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    return near_box(lo, hi, margin);
  }
  // The runs of consecutive segments of `line` near the canvas (long rings are mostly far away).
  std::vector<std::vector<cv::Point>> runs(const Polyline& line, double margin) const {
    std::vector<std::vector<cv::Point>> out;
    std::vector<cv::Point> cur;
    for (size_t i = 0; i + 1 < line.size(); ++i) {
      if (near_segment(line[i], line[i + 1], margin)) {
        if (cur.empty()) cur.push_back(px(line[i]));
        cur.push_back(px(line[i + 1]));
      } else if (!cur.empty()) {
        out.push_back(cur);
        cur.clear();
      }
    }
    if (cur.size() >= 2) out.push_back(cur);
    return out;
  }
  void stroke(const Polyline& line, const cv::Vec3f& color, double width_m) {
    const int thickness = std::max(1, static_cast<int>(std::lround(width_m / texel)));
    auto r = runs(line, width_m + 1.0);
    // Fewer, longer segments (within a quarter texel): every joint of a thick line costs a round cap.
    for (auto& run : r) {
      std::vector<cv::Point> simple;
      cv::approxPolyDP(run, simple, 0.25 * kScale, false);
      if (simple.size() >= 2) run = std::move(simple);
    }
    if (!r.empty()) cv::polylines(image, r, false, scalar(color), thickness, cv::LINE_AA, kShift);
  }
  void fill(const Polyline& ring, const cv::Vec3f& color) {
    if (!near_line(ring, 1.0)) return;
    std::vector<cv::Point> pts;
    for (const auto& p : ring) pts.push_back(px(p));
    cv::fillPoly(image, std::vector<std::vector<cv::Point>>{pts}, scalar(color), cv::LINE_AA, kShift);
  }
};

// Pieces [dash, gap, dash, ...] of a line by arc length.
std::vector<Polyline> dashes(const Polyline& line, double dash, double gap) {
  std::vector<Polyline> out;
  Polyline cur;
  double along = 0;  // position within the current dash+gap period
  bool on = true;
  cur.push_back(line.front());
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    Eigen::Vector2d a = line[i];
    const Eigen::Vector2d b = line[i + 1];
    double remaining = (b - a).norm();
    while (remaining > 1e-9) {
      const double limit = on ? dash : gap;
      const double step = std::min(remaining, limit - along);
      const Eigen::Vector2d p = a + (b - a).normalized() * step;
      if (on) cur.push_back(p);
      along += step;
      remaining -= step;
      a = p;
      if (along >= limit - 1e-9) {
        along = 0;
        if (on && cur.size() >= 2) out.push_back(cur);
        cur.clear();
        on = !on;
        if (on) cur.push_back(a);
      }
    }
  }
  if (on && cur.size() >= 2) out.push_back(cur);
  return out;
}

// The band [offset - half_width, offset + half_width] (m, + = left) along a line, as a ring.
Polyline band(const Polyline& line, double offset, double half_width) {
  const size_t n = line.size();
  std::vector<Eigen::Vector2d> normals(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d t = (line[std::min(i + 1, n - 1)] - line[i == 0 ? 0 : i - 1]).normalized();
    normals[i] = {-t.y(), t.x()};
  }
  Polyline ring;
  for (size_t i = 0; i < n; ++i) ring.push_back(line[i] + (offset + half_width) * normals[i]);
  for (size_t i = n; i-- > 0;) ring.push_back(line[i] + (offset - half_width) * normals[i]);
  return ring;
}

cv::Vec3f mix(const cv::Vec3f& a, const cv::Vec3f& b, double t) {
  return a * static_cast<float>(1 - t) + b * static_cast<float>(t);
}

// The texture's extent: the box grown to whole kCell-texel cells of the global texel grid.
struct CellGrid {
  int64_t icx = 0, icy = 0;  // global cell index of the first cell (x, y)
  int cells = 0;             // cells per texel row
  int size = 0, rows = 0;    // texels per row, texel rows
};

// Grows the box [lo, hi] (m) to whole cells of the global grid of `texel` m texels.
CellGrid cell_grid(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double texel) {
  const double cell_m = kCell * texel;
  const int64_t icx = static_cast<int64_t>(std::floor(lo.x() / cell_m));
  const int64_t icy = static_cast<int64_t>(std::floor(lo.y() / cell_m));
  const int cells_x = static_cast<int>(std::ceil(hi.x() / cell_m)) - static_cast<int>(icx) + 1;
  const int cells_y = static_cast<int>(std::ceil(hi.y() / cell_m)) - static_cast<int>(icy) + 1;
  const int cells = cells_x;
  const int size = cells_x * kCell, rows = cells_y * kCell;
  CellGrid g;
  g.icx = icx;
  g.icy = icy;
  g.cells = cells;
  g.size = size;
  g.rows = rows;
  return g;
}

// Terrain everywhere (row 0 by hand, then row copies: much faster than a 3-channel setTo).
void fill_terrain(cv::Mat& image, const SceneLook& look, int size, int rows) {
  const cv::Vec3b t(cv::saturate_cast<uchar>(look.terrain[0]), cv::saturate_cast<uchar>(look.terrain[1]),
                    cv::saturate_cast<uchar>(look.terrain[2]));
  auto* first = image.ptr<cv::Vec3b>(0);
  for (int c = 0; c < size; ++c) first[c] = t;
  for (int r = 1; r < rows; ++r) std::memcpy(image.ptr(r), first, static_cast<size_t>(size) * 3);
}

// Kerbs and sidewalks: bands around every road surface ring; the asphalt fill then covers their
// inner halves (and the parts inside other surfaces).
void paint_surfaces(Canvas& canvas, const RoadNetwork& network, const SceneLook& look) {
  const double outer = look.kerb_width + look.sidewalk_width;
  if (look.sidewalk_width > 0) {
    for (const auto& s : network.surfaces) canvas.stroke(s.polygon.exterior, look.sidewalk, 2 * outer);
  }
  for (const auto& s : network.surfaces) canvas.stroke(s.polygon.exterior, look.kerb, 2 * look.kerb_width);
  for (const auto& s : network.surfaces) canvas.fill(s.polygon.exterior, look.asphalt);
}

// Divider paint near the canvas: solid or dashed, single or double, white or yellow.
void paint_dividers(Canvas& canvas, const RoadNetwork& network, const cv::Vec3f& white, const cv::Vec3f& yellow) {
  for (const auto& d : network.dividers) {
    if (!canvas.near_line(d.line, 1.0)) continue;
    const cv::Vec3f& color = d.color == PaintColor::kYellow ? yellow : white;
    const std::vector<Polyline> pieces = d.dashed ? dashes(d.line, d.dash, d.gap) : std::vector<Polyline>{d.line};
    for (const auto& piece : pieces) {
      if (d.double_line) {
        canvas.fill(band(piece, 0.1 + d.width / 2, d.width / 2), color);
        canvas.fill(band(piece, -0.1 - d.width / 2, d.width / 2), color);
      } else {
        canvas.fill(band(piece, 0, d.width / 2), color);
      }
    }
  }
}

// Zebra stripes (running along the road) of every crossing near the canvas.
void paint_crossings(Canvas& canvas, const RoadNetwork& network, const cv::Vec3f& white) {
  for (const auto& c : network.crossings) {
    if (!canvas.near(c.center, 20.0)) continue;
    const Eigen::Vector2d a = c.along, n(-c.along.y(), c.along.x());
    const Eigen::Vector2d base = c.center + c.offset_across * n;
    for (double v = -c.half_across + 0.3; v + 0.1 < c.half_across - 0.3; v += c.stripe + c.stripe_gap) {
      const double v1 = std::min(v + c.stripe, c.half_across - 0.3);
      Polyline stripe = {base + v * n - c.half_along * a, base + v * n + c.half_along * a,
                         base + v1 * n + c.half_along * a, base + v1 * n - c.half_along * a};
      canvas.fill(stripe, white);
    }
  }
}

// The per-texel noise: a 256 x 256 tile of hashed values (relative gain offsets).
std::vector<float> fine_noise_tile(const SceneLook& look) {
  std::vector<float> tile(256 * 256);
  const float fine = static_cast<float>(2.0 * look.fine_noise / 510.0);
  for (int r = 0; r < 256; ++r) {
    for (int c = 0; c < 256; ++c) {
      const uint32_t h = hash_noise(c, r, look.noise_key);
      tile[static_cast<size_t>(r * 256 + c)] = fine * (static_cast<float>((h & 0xFF) + ((h >> 8) & 0xFF)) - 255.0f);
    }
  }
  return tile;
}

// Texture: multiplies every texel by 1 + the ~1 m patches (bilinear between hashed cell values)
// + the per-texel noise `tile`, both indexed by the global texel number, so they do not swim
// between frames.
void apply_noise(cv::Mat& image, const SceneLook& look, const CellGrid& grid, const std::vector<float>& tile) {
  const int64_t icx = grid.icx, icy = grid.icy;
  const int cells = grid.cells, size = grid.size, rows = grid.rows;
  const int64_t ix0 = icx * kCell, iy0 = icy * kCell;
  auto cell_value = [&](int64_t cx, int64_t cy) {
    const uint32_t h = hash_noise(cx, cy, look.noise_key ^ 0x5bd1e995u);
    return static_cast<float>(look.coarse_noise * ((h & 0xFFFF) / 32767.5 - 1.0));
  };
  std::vector<float> top(static_cast<size_t>(cells + 2)), bottom(top.size()), coarse_row(static_cast<size_t>(size));
  for (int r = 0; r < rows; ++r) {
    // Cell values are centred on cell centres: interpolate between the rows of centres around r.
    const double fy = (r + 0.5) / kCell - 0.5;
    const int64_t cy = static_cast<int64_t>(std::floor(fy));
    const float ay = static_cast<float>(fy - static_cast<double>(cy));
    if (r == 0 || (r + kCell / 2) % kCell == 0) {
      for (int c = 0; c <= cells + 1; ++c) {
        top[static_cast<size_t>(c)] = cell_value(icx + c - 1, icy + cy);
        bottom[static_cast<size_t>(c)] = cell_value(icx + c - 1, icy + cy + 1);
      }
    }
    for (int c = 0; c < size; ++c) {
      const double fx = (c + 0.5) / kCell - 0.5 + 1.0;  // +1: index 0 of top/bottom is cell -1
      const int cx = static_cast<int>(fx);
      const float ax = static_cast<float>(fx - cx);
      const float t =
          top[static_cast<size_t>(cx)] + ax * (top[static_cast<size_t>(cx + 1)] - top[static_cast<size_t>(cx)]);
      const float b = bottom[static_cast<size_t>(cx)] +
                      ax * (bottom[static_cast<size_t>(cx + 1)] - bottom[static_cast<size_t>(cx)]);
      coarse_row[static_cast<size_t>(c)] = t + ay * (b - t);
    }
    uchar* row = image.ptr<uchar>(r);
    const float* noise_row = tile.data() + ((iy0 + r) & 255) * 256;
    for (int c = 0; c < size; ++c) {
      // Gain in 8.8 fixed point; branch-free clamp to 255.
      const int f = static_cast<int>((1.0f + coarse_row[static_cast<size_t>(c)] + noise_row[(ix0 + c) & 255]) * 256.0f);
      const int g = f < 0 ? 0 : f;
      uchar* px = row + 3 * c;
      for (int k = 0; k < 3; ++k) px[k] = static_cast<uchar>(std::min((px[k] * g + 128) >> 8, 255));
    }
  }
}

}  // namespace

GroundTexture::GroundTexture(const RoadNetwork& network, const SceneLook& look, const Eigen::Vector2d& center,
                             double half_extent, double texel)
    : GroundTexture(network, look, center - Eigen::Vector2d::Constant(half_extent),
                    center + Eigen::Vector2d::Constant(half_extent), texel) {}

GroundTexture::GroundTexture(const RoadNetwork& network, const SceneLook& look, const Eigen::Vector2d& lo,
                             const Eigen::Vector2d& hi, double texel)
    : texel_(texel) {
  if (!(texel > 0) || !(hi.x() > lo.x()) || !(hi.y() > lo.y())) {
    throw input_error("ground texture", "texel must be > 0 and the box non-empty");
  }
  const CellGrid grid = cell_grid(lo, hi, texel);
  const int64_t icx = grid.icx, icy = grid.icy;
  const int size = grid.size, rows = grid.rows;
  x0_ = static_cast<double>(icx * kCell) * texel;
  y0_ = static_cast<double>(icy * kCell) * texel;
  cv::Mat image(rows, size, CV_8UC3);
  fill_terrain(image, look, size, rows);
  Canvas canvas{image, x0_, y0_, texel};

  paint_surfaces(canvas, network, look);

  // Paint, blended against the asphalt by the scene's wear.
  const cv::Vec3f white = mix(look.asphalt, look.white, look.paint_alpha);
  const cv::Vec3f yellow = mix(look.asphalt, look.yellow, look.paint_alpha);
  paint_dividers(canvas, network, white, yellow);
  paint_crossings(canvas, network, white);

  const std::vector<float> tile = fine_noise_tile(look);
  apply_noise(image, look, grid, tile);

  levels_.push_back(image);
  while (levels_.size() < 8 && std::min(levels_.back().rows, levels_.back().cols) > 32) {
    cv::Mat down;
    cv::pyrDown(levels_.back(), down);
    levels_.push_back(down);
  }
}

cv::Vec3f GroundTexture::bilinear(int level, double fx, double fy) const {
  const cv::Mat& m = levels_[static_cast<size_t>(level)];
  fx = std::clamp(fx, 0.0, m.cols - 1.001);
  fy = std::clamp(fy, 0.0, m.rows - 1.001);
  const int x = static_cast<int>(fx), y = static_cast<int>(fy);
  const float ax = static_cast<float>(fx - x), ay = static_cast<float>(fy - y);
  const auto* r0 = m.ptr<cv::Vec3b>(y) + x;
  const auto* r1 = m.ptr<cv::Vec3b>(y + 1) + x;
  cv::Vec3f out;
  for (int k = 0; k < 3; ++k) {
    const float top = r0[0][k] + ax * (r0[1][k] - r0[0][k]);
    const float bottom = r1[0][k] + ax * (r1[1][k] - r1[0][k]);
    out[k] = top + ay * (bottom - top);
  }
  return out;
}

cv::Vec3f GroundTexture::sample(double x, double y, float lod) const {
  const float l = std::clamp(lod, 0.0f, static_cast<float>(levels_.size() - 1));
  const int l0 = static_cast<int>(l);
  const float t = l - static_cast<float>(l0);
  const double u = (x - x0_) / texel_, v = (y - y0_) / texel_;
  auto at = [&](int level) {
    const double s = std::ldexp(1.0, -level);
    return bilinear(level, u * s - 0.5, v * s - 0.5);
  };
  const cv::Vec3f a = at(l0);
  if (t < 1e-3f || l0 + 1 >= num_levels()) return a;
  return a + (at(l0 + 1) - a) * t;
}

}  // namespace flexmap::data::synthetic
