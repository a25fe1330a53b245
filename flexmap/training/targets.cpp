#include "flexmap/training/targets.h"

#include <algorithm>
#include <cmath>

#include "flexmap/core/error.h"

namespace flexmap::training {

namespace {

constexpr double kRangeEps = 1e-6;  // normalised units a GT point may lie outside [0, 1]

std::string element_name(size_t i, const geometry::ViewElement& e) {
  return "GT element " + std::to_string(i) + " (class " + std::to_string(e.cls) + ")";
}

}  // namespace

ViewTargets build_view_targets(const std::vector<geometry::ViewElement>& gt, const std::vector<double>& bev_range,
                               int64_t num_points, const std::string& context) {
  if (bev_range.size() != 4 || !(bev_range[2] > bev_range[0]) || !(bev_range[3] > bev_range[1]))
    throw input_error(context, "bev_range must be [x_min, y_min, x_max, y_max] with x_max > x_min, y_max > y_min");
  if (num_points < 2) throw input_error(context, "targets need num_points >= 2, got " + std::to_string(num_points));
  const int64_t P = num_points;
  const int64_t K = P - 1;  // distinct vertices of a ring
  const double x0 = bev_range[0], y0 = bev_range[1];
  const double w = bev_range[2] - bev_range[0], h = bev_range[3] - bev_range[1];

  int64_t O = 2;
  for (size_t i = 0; i < gt.size(); ++i) {
    const auto& e = gt[i];
    if (static_cast<int64_t>(e.points.size()) != P)
      throw input_error(context, element_name(i, e) + " has " + std::to_string(e.points.size()) + " points, expected " +
                                     std::to_string(P) + " (resample it first)");
    if (e.cls < 0) throw input_error(context, element_name(i, e) + ": negative class id");
    if (e.closed) {
      if (P < 4) throw input_error(context, element_name(i, e) + ": a closed ring needs num_points >= 4");
      if ((e.points.front() - e.points.back()).norm() > 1e-6)
        throw input_error(context, element_name(i, e) + " is closed but its last point does not repeat its first");
      O = std::max(O, 2 * K);
    }
  }
  const int64_t G = static_cast<int64_t>(gt.size());
  // host: one view's targets, built by the loader's workers and filled through accessors
  auto labels = torch::empty({G}, torch::kInt64);                // host: as above
  auto orderings = torch::empty({G, O, P, 2}, torch::kFloat32);  // host: as above
  auto valid = torch::zeros({G, O}, torch::kBool);               // host: as above
  auto points_m = torch::empty({G, P, 2}, torch::kFloat32);      // host: as above
  auto lab = labels.accessor<int64_t, 1>();
  auto ord = orderings.accessor<float, 4>();
  auto val = valid.accessor<bool, 2>();
  auto pm = points_m.accessor<float, 3>();

  std::vector<double> uv(2 * P);  // normalised ordering 0
  for (int64_t g = 0; g < G; ++g) {
    const auto& e = gt[g];
    lab[g] = e.cls;
    for (int64_t i = 0; i < P; ++i) {
      const double x = e.points[i].x(), y = e.points[i].y();
      const double u = (x - x0) / w, v = (y - y0) / h;
      if (!std::isfinite(u) || !std::isfinite(v) || u < -kRangeEps || u > 1 + kRangeEps || v < -kRangeEps ||
          v > 1 + kRangeEps)
        throw input_error(context, element_name(g, e) + ": point " + std::to_string(i) + " (" + std::to_string(x) +
                                       ", " + std::to_string(y) + ") m lies outside bev_range");
      uv[2 * i] = std::clamp(u, 0.0, 1.0);
      uv[2 * i + 1] = std::clamp(v, 0.0, 1.0);
      pm[g][i][0] = static_cast<float>(x);
      pm[g][i][1] = static_cast<float>(y);
    }
    // source(o, i): index into ordering 0 of point i of ordering o.
    auto fill = [&](int64_t o, auto source) {
      for (int64_t i = 0; i < P; ++i) {
        const int64_t s = source(i);
        ord[g][o][i][0] = static_cast<float>(uv[2 * s]);
        ord[g][o][i][1] = static_cast<float>(uv[2 * s + 1]);
      }
    };
    int64_t used = 0;
    if (!e.closed) {
      fill(0, [&](int64_t i) { return i; });
      fill(1, [&](int64_t i) { return P - 1 - i; });
      used = 2;
    } else {
      for (int64_t k = 0; k < K; ++k) {
        // i == P - 1 re-appends the ordering's first point (i = 0).
        fill(k, [&](int64_t i) { return (((i % K) - k) % K + K) % K; });
        fill(K + k, [&](int64_t i) { return K - 1 - (((i % K) - k) % K + K) % K; });
      }
      used = 2 * K;
    }
    for (int64_t o = 0; o < used; ++o) val[g][o] = true;
    for (int64_t o = used; o < O; ++o) fill(o, [&](int64_t i) { return i; });
  }
  return {labels, orderings, valid, points_m};
}

BatchedTargets batch_targets(const std::vector<ViewTargets>& targets, int64_t num_points, const torch::Device& device,
                             const std::vector<std::string>& contexts) {
  const int64_t V = static_cast<int64_t>(targets.size());
  int64_t G = 0, O = 1;
  BatchedTargets out;
  out.num_gt.resize(V);
  for (int64_t v = 0; v < V; ++v) {
    const auto& t = targets[v];
    const std::string name = v < static_cast<int64_t>(contexts.size()) ? contexts[v] : "view " + std::to_string(v);
    if (!t.orderings.defined() || t.orderings.dim() != 4 || t.orderings.size(1) < 2 || t.orderings.size(3) != 2 ||
        !t.labels.defined() || t.labels.size(0) != t.orderings.size(0) || !t.valid.defined())
      throw input_error(name, "targets are not built (see build_view_targets)");
    if (t.num_points() != num_points)
      throw input_error(name, "targets have " + std::to_string(t.num_points()) + " points per element, the model " +
                                  std::to_string(num_points));
    out.num_gt[v] = t.num_gt();
    G = std::max(G, t.num_gt());
    O = std::max(O, t.orderings.size(1));
  }
  // Rings: elements with more than 2 valid orderings.
  std::vector<std::vector<int64_t>> rings(V);
  int64_t R = 0;
  for (int64_t v = 0; v < V; ++v) {
    const auto count = targets[v].valid.sum(1).to(torch::kCPU);
    const auto c = count.accessor<int64_t, 1>();
    for (int64_t g = 0; g < c.size(0); ++g)
      if (c[g] > 2) rings[v].push_back(g);
    R = std::max(R, static_cast<int64_t>(rings[v].size()));
  }
  // host: filled through accessors, then moved to `device` below
  auto labels = torch::zeros({V, G}, torch::kInt64);                              // host: as above
  auto orderings = torch::zeros({V, G, O, num_points, 2}, torch::kFloat32);       // host: as above
  auto valid = torch::zeros({V, G, O}, torch::kBool);                             // host: as above
  auto ring_index = torch::full({V, R}, G, torch::kInt64);                        // host: as above
  auto ring_orderings = torch::zeros({V, R, O, num_points, 2}, torch::kFloat32);  // host: as above
  auto ring_valid = torch::zeros({V, R, O}, torch::kBool);                        // host: as above
  for (int64_t v = 0; v < V; ++v) {
    const auto& t = targets[v];
    const int64_t g = t.num_gt(), o = t.orderings.size(1);
    if (g == 0) continue;
    labels[v].narrow(0, 0, g).copy_(t.labels);
    orderings[v].narrow(0, 0, g).narrow(1, 0, o).copy_(t.orderings);
    valid[v].narrow(0, 0, g).narrow(1, 0, o).copy_(t.valid);
    for (size_t r = 0; r < rings[v].size(); ++r) {
      const int64_t gr = rings[v][r];
      ring_index[v][r] = gr;
      ring_orderings[v][r].narrow(0, 0, o).copy_(t.orderings[gr]);
      ring_valid[v][r].narrow(0, 0, o).copy_(t.valid[gr]);
    }
  }
  out.labels = labels.to(device);
  out.orderings = orderings.to(device);
  out.valid = valid.to(device);
  out.ring_index = ring_index.to(device);
  out.ring_orderings = ring_orderings.to(device);
  out.ring_valid = ring_valid.to(device);
  return out;
}

}  // namespace flexmap::training
