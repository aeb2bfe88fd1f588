// Host-side batch preparation shared by every backend (docs/rendering.md): validation, forward
// kinematics, camera → part transforms, screen bounds and regions of interest.
#include "hypotrack/render/batch_setup.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <fmt/format.h>
#include <glm/gtc/matrix_inverse.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

// The std430 layouts mirrored in shaders/: scalar members only, so std430 offsets equal C++ ones.
static_assert(sizeof(PrimitiveParams) == 32);
static_assert(offsetof(PrimitiveParams, kind) == 0 && offsetof(PrimitiveParams, l_divisions) == 4 &&
              offsetof(PrimitiveParams, theta_divisions) == 8 && offsetof(PrimitiveParams, label_base) == 12 &&
              offsetof(PrimitiveParams, radius0) == 16 && offsetof(PrimitiveParams, taper) == 24 &&
              offsetof(PrimitiveParams, length) == 28);
static_assert(sizeof(PartInstance) == 64);
static_assert(offsetof(PartInstance, camera_to_part) == 0 && offsetof(PartInstance, x0) == 48 &&
              offsetof(PartInstance, y0) == 52 && offsetof(PartInstance, x1) == 56 && offsetof(PartInstance, y1) == 60);
static_assert(sizeof(Footprint) == 64);
static_assert(sizeof(ViewParams) == 32);
static_assert(offsetof(ViewParams, scale_x) == 0 && offsetof(ViewParams, offset_x) == 4 &&
              offsetof(ViewParams, scale_y) == 8 && offsetof(ViewParams, offset_y) == 12 &&
              offsetof(ViewParams, orthographic) == 16 && offsetof(ViewParams, width) == 20 &&
              offsetof(ViewParams, height) == 24);

namespace {

// Depth in front of which a bounding-box corner must lie for its projection to bound the part.
constexpr double kMinCornerDepth = 1e-4;

bool finite_positive(double x) { return std::isfinite(x) && x > 0; }

void validate_body(const BodyModel& body, const Skeleton& skeleton) {
  if (body.parts.empty()) throw Error("render request: the body model has no parts");
  if (body.parts.size() > 0xFFFEu) throw Error("render request: more than 65534 body parts cannot be labelled");
  for (std::size_t p = 0; p < body.parts.size(); ++p) {
    const Part& part = body.parts[p];
    const std::string where = fmt::format("render request: part {} '{}'", p, part.name);
    if (part.bone < 0 || part.bone >= static_cast<int>(skeleton.joints.size()))
      throw Error(fmt::format("{} refers to joint {}, but the skeleton has {} joints", where, part.bone,
                              skeleton.joints.size()));
    const Primitive& prim = part.primitive;
    if (!finite_positive(prim.radius0.x) || !finite_positive(prim.radius0.y) || !finite_positive(prim.length))
      throw Error(where + ": primitive radii and length must be finite and positive");
    if (prim.kind == PrimitiveKind::Cone && !finite_positive(prim.taper))
      throw Error(where + ": cone taper must be finite and positive");
    if (prim.kind != PrimitiveKind::Cone && prim.kind != PrimitiveKind::Ellipsoid && prim.kind != PrimitiveKind::Box)
      throw Error(where + ": unknown primitive kind");
    if (part.grid.l_divisions < 1 || part.grid.theta_divisions < 1 ||
        region_count(part) > 0xFFFF)
      throw Error(where + ": surface grid needs 1..65535 regions with at least one division along l and θ");
  }
}

void validate_observation(const ViewObservation& obs, const Camera& camera, std::size_t v) {
  const std::string where = fmt::format("render request: observation of view {}", v);
  if (obs.width != camera.width || obs.height != camera.height)
    throw Error(fmt::format("{} is {}x{} but its camera is {}x{}", where, obs.width, obs.height, camera.width,
                            camera.height));
  const std::size_t pixels = static_cast<std::size_t>(obs.width) * static_cast<std::size_t>(obs.height);
  if (obs.bins.size() != pixels)
    throw Error(fmt::format("{}: colour-bin image has {} pixels, expected {}", where, obs.bins.size(), pixels));
  if (obs.foreground.size() != pixels)
    throw Error(fmt::format("{}: foreground map has {} pixels, expected {}", where, obs.foreground.size(), pixels));
  if (!obs.edge_distance.empty() && obs.edge_distance.size() != pixels)
    throw Error(fmt::format("{}: edge distance image has {} pixels, expected {} (or none)", where,
                            obs.edge_distance.size(), pixels));
  const auto bad = std::find_if(obs.bins.begin(), obs.bins.end(), [](std::uint16_t b) { return b >= kColourBins; });
  if (bad != obs.bins.end())
    throw Error(fmt::format("{}: colour bin {} at pixel {} is out of range (< {})", where, *bad,
                            bad - obs.bins.begin(), kColourBins));
}

// The part-frame corners of a convex solid holding the primitive: (±x[s], ±y[s], z[s]) with s = 0
// at z = 0 and s = 1 at z = length. A truncated cone is the convex hull of its two end ellipses,
// so the frustum of the rectangles around them holds it: its far end is `taper` times the near
// one, where a box would keep the wider end's size.
struct CornerFrame {
  double x[2], y[2], z[2];
};

CornerFrame corner_frame(const Primitive& prim) {
  const double far = prim.kind == PrimitiveKind::Cone ? prim.taper : 1.0;
  return {{prim.radius0.x * 1.0, prim.radius0.x * far}, {prim.radius0.y * 1.0, prim.radius0.y * far}, {0.0, prim.length}};
}

// The 8 corners in camera space, corner k = (k & 1 ? +x : −x, k & 2 ? +y : −y, k & 4 ? far : near),
// bit for bit glm's `m * dvec4(corner, 1)`: ((m0·x + m1·y) + (m2·z + m3·1)), where m0·(−x) is
// −(m0·x) exactly, so the products are taken once per end.
std::array<glm::dvec3, 8> camera_corners(const glm::dmat4& m, const CornerFrame& f) {
  std::array<glm::dvec3, 8> out;
  for (int s = 0; s < 2; ++s) {
    const glm::dvec3 mx = glm::dvec3(m[0]) * f.x[s], my = glm::dvec3(m[1]) * f.y[s];
    const glm::dvec3 mz = glm::dvec3(m[2]) * f.z[s] + glm::dvec3(m[3]);
    out[4 * s + 0] = (-mx - my) + mz;
    out[4 * s + 1] = (mx - my) + mz;
    out[4 * s + 2] = (-mx + my) + mz;
    out[4 * s + 3] = (mx + my) + mz;
  }
  return out;
}

// a · b for 4×4 matrices, bit for bit glm's operator* (column c = ((a0·b_c0 + a1·b_c1) + a2·b_c2) +
// a3·b_c3, every element rounded alike), on vectors of four doubles and inlined: glm's
// out-of-line scalar version was a sixth of the batch preparation.
glm::dmat4 multiply(const glm::dmat4& a, const glm::dmat4& b) {
  typedef double v4d __attribute__((vector_size(32)));
  static_assert(sizeof(glm::dmat4) == 4 * sizeof(v4d));
  v4d ac[4];
  std::memcpy(ac, &a, sizeof ac);
  glm::dmat4 out;
  for (int c = 0; c < 4; ++c) {
    v4d r = ac[0] * b[c][0];
    r = r + ac[1] * b[c][1];
    r = r + ac[2] * b[c][2];
    r = r + ac[3] * b[c][3];
    std::memcpy(&out[c], &r, sizeof r);
  }
  return out;
}

void set_empty(PartInstance& inst) { inst.x0 = inst.y0 = inst.x1 = inst.y1 = 0; }

bool lex_less(const glm::dvec2& a, const glm::dvec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// Sorts 8 points by lex_less with the 19 compare-exchanges of the optimal sorting network, as
// selects: std::sort's insertion sort mispredicted a branch per step. Points that compare equal
// are equal, so the order is std::sort's.
void sort8(std::array<glm::dvec2, 8>& p) {
  static constexpr std::array<std::array<int, 2>, 19> kNetwork{{{0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6},
                                                                {3, 7}, {0, 1}, {2, 3}, {4, 5}, {6, 7}, {2, 4}, {3, 5},
                                                                {1, 4}, {3, 6}, {1, 2}, {3, 4}, {5, 6}}};
  for (const auto& [i, j] : kNetwork) {
    const bool swap = lex_less(p[j], p[i]);
    const glm::dvec2 lo = swap ? p[j] : p[i], hi = swap ? p[i] : p[j];
    p[i] = lo;
    p[j] = hi;
  }
}

// Convex hull (Andrew's monotone chain) of up to 8 points, padded to 8 vertices.
Footprint convex_footprint(std::array<glm::dvec2, 8> points, int count) {
  if (count == 8)
    sort8(points);
  else
    std::sort(points.begin(), points.begin() + count, lex_less);
  auto cross = [](const glm::dvec2& o, const glm::dvec2& a, const glm::dvec2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  std::array<glm::dvec2, 16> hull;
  int n = 0;
  for (int i = 0; i < count; ++i) {   // lower chain
    while (n >= 2 && cross(hull[n - 2], hull[n - 1], points[i]) <= 0) --n;
    hull[n++] = points[i];
  }
  for (int i = count - 2, lower = n + 1; i >= 0; --i) {   // upper chain
    while (n >= lower && cross(hull[n - 2], hull[n - 1], points[i]) <= 0) --n;
    hull[n++] = points[i];
  }
  if (n > 1) --n;   // the last point repeats the first
  Footprint out{};
  for (int k = 0; k < 8; ++k) {
    const glm::dvec2& q = hull[std::min(k, n - 1)];
    out.xy[2 * k] = static_cast<float>(q.x);
    out.xy[2 * k + 1] = static_cast<float>(q.y);
  }
  return out;
}

Footprint rectangle_footprint(const PartInstance& inst) {
  const std::array<glm::dvec2, 8> corners{glm::dvec2(inst.x0, inst.y0), glm::dvec2(inst.x1, inst.y0),
                                          glm::dvec2(inst.x1, inst.y1), glm::dvec2(inst.x0, inst.y1)};
  return convex_footprint(corners, 4);
}

}  // namespace

void footprint_span(const Footprint& footprint, int v, int& x0, int& x1) {
  const float y = static_cast<float>(v) + 0.5f;
  float lo = 3.0e38f, hi = -3.0e38f;
  for (int k = 0; k < 8; ++k) {
    const float ax = footprint.xy[2 * k], ay = footprint.xy[2 * k + 1];
    const float bx = footprint.xy[(2 * k + 2) % 16], by = footprint.xy[(2 * k + 3) % 16];
    if (std::min(ay, by) <= y && y <= std::max(ay, by)) {
      const float x = ay == by ? ax : ax + (y - ay) / (by - ay) * (bx - ax);
      const float x_other = ay == by ? bx : x;
      lo = std::min({lo, x, x_other});
      hi = std::max({hi, x, x_other});
    }
  }
  // Pixel u is covered when lo <= u + 0.5 <= hi, widened by kSpanMargin for the float rounding
  // of rays and hull (about 1e-4 pixels). Clamped first: a corner near the camera projects far
  // outside any image.
  constexpr float kFar = 16777216.0f;
  x0 = lo <= hi ? static_cast<int>(std::ceil(std::clamp(lo - 0.5f - kSpanMargin, -kFar, kFar))) : 0;
  x1 = lo <= hi ? static_cast<int>(std::floor(std::clamp(hi - 0.5f + kSpanMargin, -kFar, kFar))) + 1 : 0;
}

void validate_request(const BatchRequest& request) {
  if (request.skeleton == nullptr) throw Error("render request: no skeleton");
  if (request.body == nullptr) throw Error("render request: no body model");
  const Skeleton& skeleton = *request.skeleton;
  const BodyModel& body = *request.body;
  if (request.hypotheses <= 0) throw Error("render request: empty batch (no hypotheses)");
  const std::size_t channels = static_cast<std::size_t>(skeleton.channel_count);
  if (request.poses.size() != static_cast<std::size_t>(request.hypotheses) * channels)
    throw Error(fmt::format("render request: {} pose values given, expected {} hypotheses x {} channels = {}",
                            request.poses.size(), request.hypotheses, channels,
                            static_cast<std::size_t>(request.hypotheses) * channels));
  for (std::size_t i = 0; i < request.poses.size(); ++i)
    if (!std::isfinite(request.poses[i]))
      throw Error(fmt::format("render request: pose of hypothesis {} has a non-finite value in channel {}",
                              i / channels, i % channels));
  validate_body(body, skeleton);
  if (request.views.empty()) throw Error("render request: no views");
  for (std::size_t v = 0; v < request.views.size(); ++v)
    validate(request.views[v], fmt::format("render request: view {}", v));
  if (!request.observations.empty()) {
    if (request.observations.size() != request.views.size())
      throw Error(fmt::format("render request: {} observations for {} views", request.observations.size(),
                              request.views.size()));
    for (std::size_t v = 0; v < request.views.size(); ++v)
      validate_observation(request.observations[v], request.views[v], v);
  }
  const int regions = body.atomic_region_count();
  int group_count = static_cast<int>(body.parts.size());
  if (request.groups != nullptr) {
    const RegionGroups& groups = *request.groups;
    if (static_cast<int>(groups.group_of.size()) != regions)
      throw Error(fmt::format("render request: group table has {} entries, the body has {} atomic regions",
                              groups.group_of.size(), regions));
    if (groups.group_count < 1 || groups.group_count >= kNoGroup)
      throw Error(fmt::format("render request: group count {} must be between 1 and {}", groups.group_count,
                              kNoGroup - 1));
    for (std::size_t r = 0; r < groups.group_of.size(); ++r) {
      const std::uint16_t g = groups.group_of[r];
      if (g != kNoGroup && g >= groups.group_count)
        throw Error(fmt::format("render request: region {} maps to group {}, but there are {} groups", r, g,
                                groups.group_count));
    }
    group_count = groups.group_count;
  }
  if (!request.reference.empty()) {
    const std::size_t expected = static_cast<std::size_t>(group_count) * kColourBins;
    if (request.reference.size() != expected)
      throw Error(fmt::format("render request: reference histograms have {} values, expected {} groups x {} bins",
                              request.reference.size(), group_count, kColourBins));
    for (std::size_t i = 0; i < expected; ++i)
      if (!(request.reference[i] >= 0.0f) || !std::isfinite(request.reference[i]))
        throw Error(fmt::format("render request: reference histogram of group {} has a negative or non-finite "
                                "value in bin {}",
                                i / kColourBins, i % kColourBins));
  }
}

RegionGroups groups_per_part(const BodyModel& body) {
  RegionGroups groups;
  groups.group_count = static_cast<int>(body.parts.size());
  groups.group_of.resize(static_cast<std::size_t>(body.atomic_region_count()));
  for (int p = 0; p < groups.group_count; ++p) {
    const int base = body.region_base(p);
    std::fill_n(groups.group_of.begin() + base, region_count(body.parts[p]), static_cast<std::uint16_t>(p));
  }
  return groups;
}

double batch_bytes(double hypotheses, int views, int parts, int joints, int channels, int groups) {
  const double per_item = parts * double(sizeof(PartInstance) + sizeof(Footprint) + sizeof(CameraBox)) + sizeof(Roi) +
                          sizeof(SilhouetteStats) + groups * double(sizeof(std::uint32_t) + sizeof(float));
  const double per_hypothesis = channels * double(sizeof(double)) + (joints + parts) * double(sizeof(glm::dmat4));
  return hypotheses * (views * per_item + per_hypothesis);
}

void prepare_batch(const BatchRequest& request, PreparedBatch& out) {
  validate_request(request);
  const Skeleton& skeleton = *request.skeleton;
  const BodyModel& body = *request.body;
  const int H = request.hypotheses;
  const int V = static_cast<int>(request.views.size());
  const int P = static_cast<int>(body.parts.size());
  out.hypotheses = H;
  out.views = V;
  out.parts = P;

  out.primitives.resize(P);
  for (int p = 0; p < P; ++p) {
    const Part& part = body.parts[p];
    PrimitiveParams& prim = out.primitives[p];
    prim.kind = static_cast<std::uint32_t>(part.primitive.kind);
    prim.l_divisions = static_cast<std::uint32_t>(part.grid.l_divisions);
    prim.theta_divisions = static_cast<std::uint32_t>(part.grid.theta_divisions);
    prim.label_base = make_label(p, 0);
    prim.radius0[0] = static_cast<float>(part.primitive.radius0.x);
    prim.radius0[1] = static_cast<float>(part.primitive.radius0.y);
    prim.taper = part.primitive.kind == PrimitiveKind::Cone ? static_cast<float>(part.primitive.taper) : 1.0f;
    prim.length = static_cast<float>(part.primitive.length);
  }

  out.view_params.resize(V);
  for (int v = 0; v < V; ++v) {
    const Camera& cam = request.views[v];
    ViewParams& vp = out.view_params[v];
    vp.scale_x = static_cast<float>(1.0 / cam.fx);
    vp.offset_x = static_cast<float>((0.5 - cam.cx) / cam.fx);
    vp.scale_y = static_cast<float>(1.0 / cam.fy);
    vp.offset_y = static_cast<float>((0.5 - cam.cy) / cam.fy);
    vp.orthographic = cam.orthographic ? 1u : 0u;
    vp.width = cam.width;
    vp.height = cam.height;
    vp.pad = 0;
  }

  const std::size_t items = static_cast<std::size_t>(H) * V;
  out.instances.resize(items * P);
  out.boxes.resize(items * P);
  out.footprints.resize(items * P);
  out.rois.resize(items);
  const std::size_t J = skeleton.joints.size();
  out.joint_world.resize(static_cast<std::size_t>(H) * J);
  out.part_world.resize(static_cast<std::size_t>(H) * P);

  std::vector<CornerFrame> frames(P);   // per part, the same for every item
  for (int p = 0; p < P; ++p) frames[p] = corner_frame(body.parts[p].primitive);
  const std::size_t channels = static_cast<std::size_t>(skeleton.channel_count);
  tbb::parallel_for(0, H, [&](int h) {
    // BodyModel::part_transforms without its per-call allocation: joint frames into batch
    // storage, then part = joint · offset.
    const std::span<glm::dmat4> joints(out.joint_world.data() + static_cast<std::size_t>(h) * J, J);
    forward_kinematics_metric(skeleton, request.poses.subspan(h * channels, channels), joints);
    // Part frames in the world, shared by every view.
    glm::dmat4* part_world = out.part_world.data() + static_cast<std::size_t>(h) * P;
    for (int p = 0; p < P; ++p)
      part_world[p] = multiply(joints[static_cast<std::size_t>(body.parts[p].bone)], body.parts[p].offset);
    for (int v = 0; v < V; ++v) {
      const Camera& cam = request.views[v];
      glm::dmat4 extrinsic(cam.R);
      extrinsic[3] = glm::dvec4(cam.t, 1.0);
      Roi& roi = out.rois[static_cast<std::size_t>(h) * V + v];
      roi = Roi{cam.width, cam.height, 0, 0};
      for (int p = 0; p < P; ++p) {
        const std::size_t index = (static_cast<std::size_t>(h) * V + v) * P + p;
        PartInstance& inst = out.instances[index];
        CameraBox& box = out.boxes[index];
        const glm::dmat4 part_to_camera = multiply(extrinsic, part_world[p]);
        const glm::dmat4 camera_to_part = glm::affineInverse(part_to_camera);
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 4; ++c) inst.camera_to_part[4 * r + c] = static_cast<float>(camera_to_part[c][r]);

        const std::array<glm::dvec3, 8> corners = camera_corners(part_to_camera, frames[p]);
        glm::dvec3 cmin(1e300), cmax(-1e300);
        glm::dvec2 pmin(1e300), pmax(-1e300);
        std::array<glm::dvec2, 8> projected;
        bool behind = false;
        for (int corner = 0; corner < 8; ++corner) {
          const glm::dvec3& c = corners[corner];
          cmin = glm::min(cmin, c);
          cmax = glm::max(cmax, c);
          if (cam.orthographic) {
            const glm::dvec2 px(cam.fx * c.x + cam.cx, cam.fy * c.y + cam.cy);
            projected[corner] = px;
            pmin = glm::min(pmin, px);
            pmax = glm::max(pmax, px);
          } else if (c.z <= kMinCornerDepth) {
            behind = true;
          } else {
            const glm::dvec2 px(cam.fx * c.x / c.z + cam.cx, cam.fy * c.y / c.z + cam.cy);
            projected[corner] = px;
            pmin = glm::min(pmin, px);
            pmax = glm::max(pmax, px);
          }
        }
        // Float camera-space bounds, enlarged so that rounding never cuts a surface point off.
        const double margin = 1e-5 * (1.0 + std::max(glm::length(cmin), glm::length(cmax)));
        for (int i = 0; i < 3; ++i) {
          box.lo[i] = static_cast<float>(cmin[i] - margin);
          box.hi[i] = static_cast<float>(cmax[i] + margin);
        }

        if (cmax.z <= 0.0) {
          set_empty(inst);   // wholly behind the image plane: no ray reaches it with t > 0
        } else if (behind) {
          inst.x0 = 0, inst.y0 = 0, inst.x1 = cam.width, inst.y1 = cam.height;
          out.footprints[index] = rectangle_footprint(inst);
        } else {
          // Pixel u is covered when its centre u + 0.5 lies in [pmin, pmax]; one more pixel of margin.
          const double x0 = std::floor(pmin.x) - 1.0, y0 = std::floor(pmin.y) - 1.0;
          const double x1 = std::ceil(pmax.x) + 1.0, y1 = std::ceil(pmax.y) + 1.0;
          inst.x0 = static_cast<std::int32_t>(std::clamp(x0, 0.0, static_cast<double>(cam.width)));
          inst.y0 = static_cast<std::int32_t>(std::clamp(y0, 0.0, static_cast<double>(cam.height)));
          inst.x1 = static_cast<std::int32_t>(std::clamp(x1, 0.0, static_cast<double>(cam.width)));
          inst.y1 = static_cast<std::int32_t>(std::clamp(y1, 0.0, static_cast<double>(cam.height)));
          if (inst.x1 <= inst.x0 || inst.y1 <= inst.y0) set_empty(inst);
          // The projection of a convex solid wholly in front of the camera is the hull of its corners.
          out.footprints[index] = convex_footprint(projected, 8);
        }
        if (inst.x1 > inst.x0) {
          roi.x0 = std::min(roi.x0, static_cast<int>(inst.x0));
          roi.y0 = std::min(roi.y0, static_cast<int>(inst.y0));
          roi.x1 = std::max(roi.x1, static_cast<int>(inst.x1));
          roi.y1 = std::max(roi.y1, static_cast<int>(inst.y1));
        }
      }
      if (roi.empty()) roi = Roi{};
    }
  });
}

}  // namespace hypotrack
