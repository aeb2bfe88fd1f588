#include "hypotrack/init/visual_hull.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

// The floor is y = 0; the grid starts a little below it for a calibration whose floor sits low.
constexpr double kBelowFloor = 0.1;

cv::Mat foreground_mask(const ViewObservation& view, int foreground) {
  const cv::Mat fg(view.height, view.width, CV_8U, const_cast<std::uint8_t*>(view.foreground.data()));
  return fg >= foreground;
}

// One view for the carving: its camera and the integral image of its foreground mask (0/1).
struct CarveView {
  const Camera* camera;
  cv::Mat sums;   // CV_32S, (height + 1) × (width + 1)
};

// Foreground pixels of integral image `s` in [x0, x1) × [y0, y1), clipped to the image.
int foreground_in(const cv::Mat& s, int x0, int y0, int x1, int y1) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  x1 = std::min(x1, s.cols - 1), y1 = std::min(y1, s.rows - 1);
  if (x1 <= x0 || y1 <= y0) return 0;
  return s.at<int>(y1, x1) - s.at<int>(y0, x1) - s.at<int>(y1, x0) + s.at<int>(y0, x0);
}

// An axis-aligned grid of voxels of side `side` from `lo`, nx × ny × nz.
struct Grid {
  glm::dvec3 lo{0.0};
  double side = 0.0;
  int nx = 0, ny = 0, nz = 0;
  std::size_t size() const { return static_cast<std::size_t>(nx) * ny * nz; }
  std::size_t index(int x, int y, int z) const { return (static_cast<std::size_t>(z) * ny + y) * nx + x; }
  glm::dvec3 centre(int x, int y, int z) const { return lo + side * glm::dvec3(x + 0.5, y + 0.5, z + 0.5); }
};

Grid grid_over(const glm::dvec3& lo, const glm::dvec3& hi, double side) {
  Grid g;
  g.lo = lo;
  g.side = side;
  g.nx = std::max(1, static_cast<int>(std::ceil((hi.x - lo.x) / side)));
  g.ny = std::max(1, static_cast<int>(std::ceil((hi.y - lo.y) / side)));
  g.nz = std::max(1, static_cast<int>(std::ceil((hi.z - lo.z) / side)));
  return g;
}

// Two views place a point only when they look at it from directions this far apart (cosine of
// the angle between them within ±kPlacingCosine): two cameras facing each other see a whole line
// through the person as foreground, and would keep a phantom along it.
constexpr double kPlacingCosine = 0.866;   // 30° to 150°

// Which voxels are kept: a vote per view that sees the voxel's centre; `in_foreground(view, u, v,
// side_px)` says whether its footprint (the voxel's side projected there) is foreground.
template <class InForeground>
std::vector<std::uint8_t> carve(const Grid& grid, std::span<const CarveView> views, InForeground in_foreground) {
  std::vector<std::uint8_t> kept(grid.size(), 0);
  std::vector<glm::dvec3> centres, agreeing;
  for (const CarveView& v : views) centres.push_back(v.camera->centre());
  for (int z = 0; z < grid.nz; ++z)
    for (int y = 0; y < grid.ny; ++y)
      for (int x = 0; x < grid.nx; ++x) {
        const glm::dvec3 p = grid.centre(x, y, z);
        int seen = 0;
        agreeing.clear();
        for (std::size_t k = 0; k < views.size(); ++k) {
          const Camera& c = *views[k].camera;
          const glm::dvec3 q = c.to_camera(p);
          if (q.z <= 1e-3) continue;
          const double u = c.fx * q.x / q.z + c.cx, w = c.fy * q.y / q.z + c.cy;
          if (u < 0.0 || w < 0.0 || u >= c.width || w >= c.height) continue;
          ++seen;
          if (in_foreground(views[k], u, w, c.fy * grid.side / q.z)) agreeing.push_back(glm::normalize(p - centres[k]));
        }
        const int yes = static_cast<int>(agreeing.size());
        if (seen < 2 || yes < seen - (seen >= 3 ? 1 : 0)) continue;
        bool placed = false;
        for (int a = 0; a < yes && !placed; ++a)
          for (int b = a + 1; b < yes && !placed; ++b)
            placed = std::abs(glm::dot(agreeing[static_cast<std::size_t>(a)], agreeing[static_cast<std::size_t>(b)])) < kPlacingCosine;
        if (placed) kept[grid.index(x, y, z)] = 1;
      }
  return kept;
}

// The largest set of kept voxels connected through faces, edges or corners; the others cleared.
int keep_largest_part(const Grid& g, std::vector<std::uint8_t>& kept) {
  std::vector<int> label(kept.size(), 0), stack;
  int labels = 0, best = 0, best_size = 0;
  for (std::size_t start = 0; start < kept.size(); ++start) {
    if (!kept[start] || label[start]) continue;
    const int id = ++labels;
    int size = 0;
    stack.assign(1, static_cast<int>(start));
    label[start] = id;
    while (!stack.empty()) {
      const auto i = static_cast<std::size_t>(stack.back());
      stack.pop_back();
      ++size;
      const int x = static_cast<int>(i % static_cast<std::size_t>(g.nx));
      const int y = static_cast<int>(i / static_cast<std::size_t>(g.nx) % static_cast<std::size_t>(g.ny));
      const int z = static_cast<int>(i / (static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny)));
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const int nx = x + dx, ny = y + dy, nz = z + dz;
            if (nx < 0 || ny < 0 || nz < 0 || nx >= g.nx || ny >= g.ny || nz >= g.nz) continue;
            const std::size_t n = g.index(nx, ny, nz);
            if (!kept[n] || label[n]) continue;
            label[n] = id;
            stack.push_back(static_cast<int>(n));
          }
    }
    if (size > best_size) best = id, best_size = size;
  }
  for (std::size_t i = 0; i < kept.size(); ++i) kept[i] = label[i] == best && best > 0 ? 1 : 0;
  return best_size;
}

// The horizontal box (x, z) a camera sees to `depth`: its centre and its image corners' rays.
std::array<glm::dvec2, 2> footprint(const Camera& c, double depth) {
  glm::dvec2 lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
  const auto add = [&](const glm::dvec3& p) {
    lo = glm::min(lo, glm::dvec2(p.x, p.z));
    hi = glm::max(hi, glm::dvec2(p.x, p.z));
  };
  add(c.centre());
  for (const auto& [x, y] : {std::pair{0.0, 0.0}, {c.width * 1.0, 0.0}, {0.0, c.height * 1.0}, {c.width * 1.0, c.height * 1.0}}) {
    const Ray r = c.ray(x, y);
    add(r.origin + depth * r.direction);
  }
  return {lo, hi};
}

}  // namespace

void VisualHullOptions::validate() const {
  if (!(voxel_m >= 0.005 && voxel_m <= 0.2)) throw Error(fmt::format("visual hull: voxel_m {} must be in [0.005, 0.2]", voxel_m));
  if (!(coarse_voxel_m >= voxel_m && coarse_voxel_m <= 1.0))
    throw Error(fmt::format("visual hull: coarse_voxel_m {} must be in [voxel_m, 1]", coarse_voxel_m));
  if (!(max_height_m > 0.5 && max_height_m <= 5.0)) throw Error(fmt::format("visual hull: max_height_m {} must be in (0.5, 5]", max_height_m));
  if (!(max_depth_m > 1.0 && max_depth_m <= 100.0)) throw Error(fmt::format("visual hull: max_depth_m {} must be in (1, 100]", max_depth_m));
  if (foreground < 1 || foreground > 255) throw Error(fmt::format("visual hull: foreground {} must be in [1, 255]", foreground));
}

VisualHull carve_visual_hull(std::span<const Camera> cameras, std::span<const ViewObservation> views, const VisualHullOptions& options) {
  options.validate();
  if (cameras.size() != views.size() || cameras.size() < 2)
    throw Error(fmt::format("visual hull: {} cameras and {} views (two or more each)", cameras.size(), views.size()));
  std::vector<CarveView> carve_views;
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    if (views[v].width != cameras[v].width || views[v].height != cameras[v].height || cameras[v].orthographic)
      throw Error(fmt::format("visual hull: view {} is {}x{}, its camera '{}' {}x{}{}", v + 1, views[v].width, views[v].height,
                              cameras[v].name, cameras[v].width, cameras[v].height, cameras[v].orthographic ? " (orthographic)" : ""));
    CarveView view{&cameras[v], {}};
    cv::Mat ones;
    foreground_mask(views[v], options.foreground).convertTo(ones, CV_8U, 1.0 / 255.0);
    cv::integral(ones, view.sums, CV_32S);
    carve_views.push_back(std::move(view));
  }

  // The coarse volume: where two or more cameras' footprints overlap, floor to max height.
  std::vector<std::array<glm::dvec2, 2>> boxes;
  for (const Camera& c : cameras) boxes.push_back(footprint(c, options.max_depth_m));
  glm::dvec2 lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
  for (std::size_t a = 0; a < boxes.size(); ++a)
    for (std::size_t b = a + 1; b < boxes.size(); ++b) {
      const glm::dvec2 l = glm::max(boxes[a][0], boxes[b][0]), h = glm::min(boxes[a][1], boxes[b][1]);
      if (l.x >= h.x || l.y >= h.y) continue;
      lo = glm::min(lo, l);
      hi = glm::max(hi, h);
    }
  VisualHull hull;
  hull.voxel_m = options.voxel_m;
  if (lo.x >= hi.x) return hull;   // no two cameras look at the same place
  const glm::dvec3 volume_lo(lo.x, -kBelowFloor, lo.y), volume_hi(hi.x, options.max_height_m, hi.y);
  const glm::dvec3 extent = volume_hi - volume_lo;
  const double coarse_side =
      std::max(options.coarse_voxel_m, std::cbrt(extent.x * extent.y * extent.z / VisualHullOptions::kMaxCoarseVoxels));
  const Grid coarse = grid_over(volume_lo, volume_hi, coarse_side);
  // Coarse: an eighth of the voxel's footprint (a square about its half-diagonal) foreground, so
  // that a limb thinner than a coarse voxel is not carved away, but specks of noise are.
  std::vector<std::uint8_t> kept = carve(coarse, carve_views, [](const CarveView& v, double u, double w, double side_px) {
    const int r = static_cast<int>(std::ceil(0.87 * side_px));
    const int x = static_cast<int>(u), y = static_cast<int>(w);
    return 8 * foreground_in(v.sums, x - r, y - r, x + r + 1, y + r + 1) >= (2 * r + 1) * (2 * r + 1);
  });
  if (keep_largest_part(coarse, kept) == 0) return hull;
  glm::ivec3 cl(coarse.nx, coarse.ny, coarse.nz), ch(-1);
  for (int z = 0; z < coarse.nz; ++z)
    for (int y = 0; y < coarse.ny; ++y)
      for (int x = 0; x < coarse.nx; ++x)
        if (kept[coarse.index(x, y, z)]) {
          cl = glm::min(cl, glm::ivec3(x, y, z));
          ch = glm::max(ch, glm::ivec3(x, y, z));
        }

  // Fine, within that part and a coarse voxel around it (the coarse voxels bridge the gaps
  // between the model's primitives, a neck's, which the fine ones leave): the footprint (half a
  // voxel each way, a pixel at least) mostly foreground.
  const glm::dvec3 fine_lo = glm::max(coarse.lo + coarse_side * (glm::dvec3(cl) - 1.0), volume_lo);
  const glm::dvec3 fine_hi = glm::min(coarse.lo + coarse_side * (glm::dvec3(ch) + 2.0), volume_hi);
  const glm::dvec3 fine_extent = fine_hi - fine_lo;
  const Grid fine = grid_over(fine_lo, fine_hi,
                              std::max(options.voxel_m, std::cbrt(fine_extent.x * fine_extent.y * fine_extent.z /
                                                                  VisualHullOptions::kMaxFineVoxels)));
  hull.voxel_m = fine.side;
  const auto near_person = [&](const glm::dvec3& p) {
    const glm::ivec3 c(glm::floor((p - coarse.lo) / coarse_side));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const glm::ivec3 n = c + glm::ivec3(dx, dy, dz);
          if (n.x >= 0 && n.y >= 0 && n.z >= 0 && n.x < coarse.nx && n.y < coarse.ny && n.z < coarse.nz && kept[coarse.index(n.x, n.y, n.z)])
            return true;
        }
    return false;
  };
  std::vector<std::uint8_t> fine_kept = carve(fine, carve_views, [](const CarveView& v, double u, double w, double side_px) {
    const double r = std::max(0.5, 0.5 * side_px);
    const int x0 = static_cast<int>(std::floor(u - r)), y0 = static_cast<int>(std::floor(w - r));
    const int x1 = std::max(x0 + 1, static_cast<int>(std::ceil(u + r))), y1 = std::max(y0 + 1, static_cast<int>(std::ceil(w + r)));
    return 2 * foreground_in(v.sums, x0, y0, x1, y1) >= (x1 - x0) * (y1 - y0);
  });
  for (int z = 0; z < fine.nz; ++z)
    for (int y = 0; y < fine.ny; ++y)
      for (int x = 0; x < fine.nx; ++x) {
        std::uint8_t& k = fine_kept[fine.index(x, y, z)];
        if (k && !near_person(fine.centre(x, y, z))) k = 0;
        hull.voxels += k;
      }
  if (hull.voxels == 0) return hull;
  kept = std::move(fine_kept);

  glm::dvec3 sum(0.0);
  double bottom = std::numeric_limits<double>::max(), top = std::numeric_limits<double>::lowest();
  for (int z = 0; z < fine.nz; ++z)
    for (int y = 0; y < fine.ny; ++y)
      for (int x = 0; x < fine.nx; ++x)
        if (kept[fine.index(x, y, z)]) {
          const glm::dvec3 p = fine.centre(x, y, z);
          sum += p;
          bottom = std::min(bottom, p.y);
          top = std::max(top, p.y);
        }
  hull.centroid = sum / static_cast<double>(hull.voxels);
  hull.location = {hull.centroid.x, 0.0, hull.centroid.z};
  hull.bottom_m = bottom - 0.5 * fine.side;
  hull.top_m = top + 0.5 * fine.side;
  // The horizontal spread's principal axes (the shoulders' line lies near the major one).
  double xx = 0.0, xz = 0.0, zz = 0.0;
  for (int z = 0; z < fine.nz; ++z)
    for (int y = 0; y < fine.ny; ++y)
      for (int x = 0; x < fine.nx; ++x)
        if (kept[fine.index(x, y, z)]) {
          const glm::dvec3 d = fine.centre(x, y, z) - hull.centroid;
          xx += d.x * d.x, xz += d.x * d.z, zz += d.z * d.z;
        }
  const double n = hull.voxels;
  xx /= n, xz /= n, zz /= n;
  const double mean = 0.5 * (xx + zz), spread = std::sqrt(0.25 * (xx - zz) * (xx - zz) + xz * xz);
  const double angle = 0.5 * std::atan2(2.0 * xz, xx - zz);
  hull.axis = {std::cos(angle), std::sin(angle)};
  hull.major_m = std::sqrt(mean + spread);
  hull.minor_m = std::sqrt(std::max(0.0, mean - spread));
  return hull;
}

ForegroundBlob largest_foreground_blob(const ViewObservation& view, int foreground) {
  cv::Mat mask = foreground_mask(view, foreground), joined, labels, stats, centroids;
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  // Parts the opening (or the gaps between a model's primitives) leave a few pixels apart, a
  // head over its neck, are one blob: labelled on the mask widened by kJoin pixels each way.
  constexpr int kJoin = 3;
  cv::dilate(mask, joined, cv::getStructuringElement(cv::MORPH_RECT, {2 * kJoin + 1, 2 * kJoin + 1}));
  const int count = cv::connectedComponentsWithStats(joined, labels, stats, centroids, 8, CV_32S);
  ForegroundBlob blob;
  int best = 0;
  for (int k = 1; k < count; ++k)
    if (stats.at<int>(k, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA) || best == 0) best = k;
  if (best == 0) return blob;
  const cv::Mat inside = mask & (labels == best);
  blob.pixels = cv::countNonZero(inside);
  const cv::Rect box = cv::boundingRect(inside);
  blob.x0 = box.x, blob.y0 = box.y, blob.x1 = box.x + box.width, blob.y1 = box.y + box.height;
  return blob;
}

BlobOnFloor blob_on_floor(const Camera& camera, const ForegroundBlob& blob) {
  BlobOnFloor out;
  if (blob.pixels == 0) return out;
  const double u = 0.5 * (blob.x0 + blob.x1);
  const Ray bottom = camera.ray(u, blob.y1);
  if (bottom.direction.y >= -1e-9) return out;
  const double t = -bottom.origin.y / bottom.direction.y;
  if (t <= 0.0) return out;
  out.on_floor = true;
  out.location = bottom.origin + t * bottom.direction;
  out.location.y = 0.0;
  // The top ray's point nearest the vertical through the floor point, by its horizontal distance.
  const Ray top = camera.ray(u, blob.y0);
  const glm::dvec2 d(top.direction.x, top.direction.z), to(out.location.x - top.origin.x, out.location.z - top.origin.z);
  const double s = glm::dot(d, d) > 1e-12 ? glm::dot(to, d) / glm::dot(d, d) : 0.0;
  out.top_m = top.origin.y + s * top.direction.y;
  return out;
}

std::string views_without_foreground(std::span<const Camera> cameras, std::span<const ViewObservation> views, int foreground) {
  std::string out;
  for (std::size_t v = 0; v < cameras.size() && v < views.size(); ++v)
    if (cv::countNonZero(foreground_mask(views[v], foreground)) == 0)
      out += fmt::format("{}camera {} ('{}')", out.empty() ? "" : ", ", v + 1, cameras[v].name);
  return out;
}

}  // namespace hypotrack
