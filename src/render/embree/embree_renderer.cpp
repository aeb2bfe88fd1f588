// Embree backend. With up to 64 parts (the body has 15) no BVH is built: the parts' footprints
// give each row its spans of candidate pixels, which go through the SIMD intersection in groups
// along the row (span_tracer.hpp). Rebuilding the BVH for every (hypothesis, view) cost about
// 7.5 µs an item, and the footprint spans already pick each pixel's few candidates. Above 64
// parts each worker thread's Embree scene, a single user geometry with one primitive per body
// part, is rebuilt for every item, and coherent 4×4 ray packets go through rtcIntersect16.
//
// Shared layers: a batch of a coarse-to-fine level moves one limb, a central difference one
// joint, so in one view consecutive items often pose most parts bit for bit alike. Such a run of
// items is a layer: its shared parts are traced once into a cached label/depth image, and each
// item copies its ROI of that image and traces only its own parts over it. Nearest hit with
// ties to the lower part does not depend on the order parts are traced in, so every pixel ends
// as a full trace leaves it and the reductions run on the same images.
//
// Why not Embree instances: an instance makes Embree transform the ray into part space with its
// own inverse and operation order, so labels would differ in the last bit from the Vulkan
// backend. The user geometry lives in camera space instead and transforms each ray with the
// shared camera_to_part matrices exactly as primitive_intersect.hpp specifies.
#include "render/embree/embree_renderer.hpp"

#include <embree3/rtcore.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <limits>
#include <mutex>
#include <vector>

#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/render/primitive_intersect.hpp"
#include "hypotrack/util/error.hpp"
#include "render/cpu_reduction.hpp"
#include "render/embree/intersect_simd.hpp"
#include "render/embree/span_tracer.hpp"

// The SIMD helpers are all inlined: no vector crosses a call (see intersect_simd.hpp).
#pragma GCC diagnostic ignored "-Wpsabi"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kTile = 4;  // 4×4 pixels per rtcIntersect16 packet
using span_tracer::kMaxDirectParts;
using simd::load;
using simd::store;

// What the user geometry's callbacks read: the current item's parts.
struct SceneData {
  const PrimitiveParams* primitives = nullptr;
  const simd::PrimitiveConstants* constants = nullptr;   // [part], per batch
  const PartInstance* instances = nullptr;
  const CameraBox* boxes = nullptr;
  bool perspective = false;  // every ray starts at the camera centre, origin (0, 0, 0)
};

void bounds_callback(const RTCBoundsFunctionArguments* args) {
  const auto* data = static_cast<const SceneData*>(args->geometryUserPtr);
  const CameraBox& box = data->boxes[args->primID];
  args->bounds_o->lower_x = box.lo[0];
  args->bounds_o->lower_y = box.lo[1];
  args->bounds_o->lower_z = box.lo[2];
  args->bounds_o->upper_x = box.hi[0];
  args->bounds_o->upper_y = box.hi[1];
  args->bounds_o->upper_z = box.hi[2];
}

// Nearest hit wins; on equal t the lower part index wins (the order-independent form of the
// part loop "strictly nearer replaces" that the other backends run). The hit's u holds the bits
// of the pixel's label, (part + 1) << 16 | region. Only u, primID and geomID are written: nothing
// reads v, Ng or instID (Embree's traversal does not, trace_rows reads u, geomID and tfar).
void record_hit(RTCHitN* hit, unsigned N, unsigned i, unsigned part, std::uint32_t label,
                const RTCIntersectFunctionNArguments* args) {
  RTCHitN_u(hit, N, i) = std::bit_cast<float>(label);
  RTCHitN_primID(hit, N, i) = part;
  RTCHitN_geomID(hit, N, i) = args->geomID;
}

void intersect_one(const RTCIntersectFunctionNArguments* args, const PrimitiveParams& prim, const float* m,
                   unsigned i) {
  const unsigned N = args->N, part = args->primID;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, N);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, N);
  const float o[3] = {RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i), RTCRayN_org_z(ray, N, i)};
  const float d[3] = {RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i), RTCRayN_dir_z(ray, N, i)};
  float& tfar = RTCRayN_tfar(ray, N, i);
  const bool tie_wins = RTCHitN_geomID(hit, N, i) != RTC_INVALID_GEOMETRY_ID && part < RTCHitN_primID(hit, N, i);
  const float t_max = tie_wins ? std::nextafter(tfar, std::numeric_limits<float>::infinity()) : tfar;
  float po[3], pd[3];
  ray_to_part(m, o, d, po, pd);
  PrimitiveHit h;
  if (!intersect_primitive(prim, po, pd, t_max, h)) return;
  tfar = h.t;
  record_hit(hit, N, i, part, prim.label_base + h.region, args);
}

// W lanes of the packet at a time through the primitive. With kFromCentre every ray starts at
// (0, 0, 0) (perspective), so the part-space origin, the same expression on zeros, is one scalar.
template <int W, bool kFromCentre>
__attribute__((always_inline)) inline void intersect_lanes(const RTCIntersectFunctionNArguments* args,
                                                           const PrimitiveParams& prim,
                                                           const simd::PrimitiveConstants& pc, const float* m) {
  using S = simd::Lanes<W>;
  using vf = typename S::vf;
  using vi = typename S::vi;
  const unsigned N = args->N, part = args->primID;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, N);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, N);
  float centre[3];
  for (int r = 0; r < 3; ++r) {
    const float* row = m + 4 * r;
    centre[r] = (((row[0] * 0.0f) + (row[1] * 0.0f)) + (row[2] * 0.0f)) + row[3];
  }
  for (unsigned g = 0; g < N; g += W) {
    const vi active = load<vi>(args->valid + g) == S::splati(-1);
    if (!S::any(active)) continue;
    const vf o[3] = {load<vf>(&RTCRayN_org_x(ray, N, g)), load<vf>(&RTCRayN_org_y(ray, N, g)),
                     load<vf>(&RTCRayN_org_z(ray, N, g))};
    const vf d[3] = {load<vf>(&RTCRayN_dir_x(ray, N, g)), load<vf>(&RTCRayN_dir_y(ray, N, g)),
                     load<vf>(&RTCRayN_dir_z(ray, N, g))};
    const vf tfar = load<vf>(&RTCRayN_tfar(ray, N, g));
    const vi geom = load<vi>(&RTCHitN_geomID(hit, N, g));
    const vi prim_ids = load<vi>(&RTCHitN_primID(hit, N, g));
    const vi tie_wins = (geom != S::splati(-1)) & (S::splati(static_cast<std::int32_t>(part)) < prim_ids);
    const vf t_max = S::hit_limit(tfar, tie_wins);
    vf po[3], pd[3];
    S::point_to_part(m, o, po);
    S::direction_to_part(m, d, pd);
    vf t;
    vi region;
    vi found;
    if constexpr (kFromCentre)
      found = S::intersect(prim, pc, centre, pd, t_max, active, t, region);
    else
      found = S::intersect(prim, pc, po, pd, t_max, active, t, region);
    if constexpr (W >= 8) {
      // Blend the hits into all W lanes (lanes not found keep their values).
      if (!S::any(found)) continue;
      store(&RTCRayN_tfar(ray, N, g), S::sel(found, t, tfar));
      const vi label = region + static_cast<std::int32_t>(prim.label_base);
      store(&RTCHitN_u(hit, N, g), S::sel(found, reinterpret_cast<vf>(label), load<vf>(&RTCHitN_u(hit, N, g))));
      store(&RTCHitN_primID(hit, N, g), S::sel(found, S::splati(static_cast<std::int32_t>(part)), prim_ids));
      store(&RTCHitN_geomID(hit, N, g), S::sel(found, S::splati(static_cast<std::int32_t>(args->geomID)), geom));
    } else {
      for (unsigned lanes = S::bits(found); lanes != 0; lanes &= lanes - 1) {
        const unsigned l = static_cast<unsigned>(__builtin_ctz(lanes));
        RTCRayN_tfar(ray, N, g + l) = t[l];
        record_hit(hit, N, g + l, part, prim.label_base + static_cast<std::uint32_t>(region[l]), args);
      }
    }
  }
}

// The portable callback: four lanes at a time, compiled for AVX2 and baseline SSE2 (target
// clones). Neither target has FMA, and the library is compiled with -ffp-contract=off anyway, so
// every lane rounds like the scalar reference. Under ThreadSanitizer only the baseline: the
// clones' ifunc resolver is instrumented too and runs during relocation, before TSan's runtime
// is up, so every binary linking it crashed at start-up.
#ifdef __SANITIZE_THREAD__
void intersect_callback(
#else
__attribute__((target_clones("avx2", "default"))) void intersect_callback(
#endif
    const RTCIntersectFunctionNArguments* args) {
  const auto* data = static_cast<const SceneData*>(args->geometryUserPtr);
  const PrimitiveParams& prim = data->primitives[args->primID];
  const simd::PrimitiveConstants& pc = data->constants[args->primID];
  const float* m = data->instances[args->primID].camera_to_part;
  const unsigned N = args->N;
  if (N % 4 == 0) {
    intersect_lanes<4, false>(args, prim, pc, m);
  } else {
    for (unsigned i = 0; i < N; ++i)
      if (args->valid[i] == -1) intersect_one(args, prim, m, i);
  }
}

// The callback on AVX2 machines: eight lanes per 256-bit vector, the 16-ray packet in two steps,
// hits blended into the packet with vector selects (measured 25% faster for the whole backend
// than four lanes). 16 lanes in AVX-512 vectors ran 1.5× slower: GCC 12 turns many of the
// combined mask comparisons into per-lane scalar code there.
__attribute__((target("avx2"))) void intersect_callback_avx2(const RTCIntersectFunctionNArguments* args) {
  const auto* data = static_cast<const SceneData*>(args->geometryUserPtr);
  const PrimitiveParams& prim = data->primitives[args->primID];
  const simd::PrimitiveConstants& pc = data->constants[args->primID];
  const float* m = data->instances[args->primID].camera_to_part;
  const unsigned N = args->N;
  if (N % 8 == 0) {
    if (data->perspective)
      intersect_lanes<8, true>(args, prim, pc, m);
    else
      intersect_lanes<8, false>(args, prim, pc, m);
  } else if (N % 4 == 0) {
    intersect_lanes<4, false>(args, prim, pc, m);
  } else {
    for (unsigned i = 0; i < N; ++i)
      if (args->valid[i] == -1) intersect_one(args, prim, m, i);
  }
}

RTCIntersectFunctionN pick_intersect_callback() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? intersect_callback_avx2 : intersect_callback;
}

// The span caster in 4 lanes (baseline SSE2) and in 8 (AVX2), as the callbacks.
using TraceSpans = void (*)(const span_tracer::Job&, bool perspective);

void trace_spans(const span_tracer::Job& job, bool perspective) {
  if (perspective)
    span_tracer::trace<4, true>(job);
  else
    span_tracer::trace<4, false>(job);
}

__attribute__((target("avx2"))) void trace_spans_avx2(const span_tracer::Job& job, bool perspective) {
  if (perspective)
    span_tracer::trace<8, true>(job);
  else
    span_tracer::trace<8, false>(job);
}

TraceSpans pick_trace_spans() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? trace_spans_avx2 : trace_spans;
}

// One worker's Embree scene and buffers; reused for every item the worker renders.
struct WorkerScratch {
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  unsigned geometry_id = 0;
  TraceSpans span_caster = pick_trace_spans();
  unsigned primitive_count = 0;
  SceneData data;
  std::vector<std::uint32_t> labels;  // the item's ROI
  std::vector<float> depth;
  std::vector<float> xs, ys;          // pixel_ray coordinates of the ROI's columns and rows
  render_detail::ReductionScratch reduction;
  double render_s = 0, reduce_s = 0;

  explicit WorkerScratch(RTCDevice device) {
    scene = rtcNewScene(device);
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);
    geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserData(geometry, &data);
    rtcSetGeometryBoundsFunction(geometry, bounds_callback, nullptr);
    rtcSetGeometryIntersectFunction(geometry, pick_intersect_callback());
    rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_LOW);
    geometry_id = rtcAttachGeometry(scene, geometry);
  }
  ~WorkerScratch() {
    if (geometry != nullptr) rtcReleaseGeometry(geometry);
    if (scene != nullptr) rtcReleaseScene(scene);
  }
  WorkerScratch(const WorkerScratch&) = delete;
  WorkerScratch& operator=(const WorkerScratch&) = delete;

  // Binds the item's parts to the scene and rebuilds its BVH (more than kMaxDirectParts parts).
  void bind(const PreparedBatch& prepared, const simd::PrimitiveConstants* constants, std::size_t item,
            bool perspective) {
    data.perspective = perspective;
    data.constants = constants;
    const unsigned parts = static_cast<unsigned>(prepared.parts);
    if (primitive_count != parts) {
      rtcSetGeometryUserPrimitiveCount(geometry, parts);
      primitive_count = parts;
    }
    data.primitives = prepared.primitives.data();
    data.instances = prepared.instances.data() + item * parts;
    data.boxes = prepared.boxes.data() + item * parts;
    rtcCommitGeometry(geometry);
    rtcCommitScene(scene);
  }
};

typedef float v4f __attribute__((vector_size(16)));
typedef std::int32_t v4i __attribute__((vector_size(16)));

// Casts the rays of ROI rows [row0, row1) through the item's BVH into its label/depth buffers,
// in 4×4 packets. Pixel ray coordinates come from per-column and per-row tables (pixel_ray's
// formula, evaluated once per column and row). Tiles that meet no part's bounds are background
// without tracing.
void trace_rows(const WorkerScratch& w, const PreparedBatch& prepared, std::size_t item, const ViewParams& view,
                const Roi& roi, int row0, int row1, const float* xs, const float* ys, std::uint32_t* labels,
                float* depth) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  const bool ortho = view.orthographic != 0;
  for (int i = 0; i < 16; ++i) {
    packet.ray.org_x[i] = packet.ray.org_y[i] = packet.ray.org_z[i] = 0.0f;
    packet.ray.dir_x[i] = packet.ray.dir_y[i] = 0.0f;
    packet.ray.dir_z[i] = 1.0f;
    packet.ray.tnear[i] = 0.0f;
    packet.ray.time[i] = 0.0f;
    packet.ray.mask[i] = 0xFFFFFFFFu;
    packet.ray.id[i] = static_cast<unsigned>(i);
    packet.ray.flags[i] = 0;
  }
  float* ray_x = ortho ? packet.ray.org_x : packet.ray.dir_x;
  float* ray_y = ortho ? packet.ray.org_y : packet.ray.dir_y;
  const PartInstance* parts = prepared.instances.data() + item * prepared.parts;
  const int aw = roi.width();
  for (int ty = row0; ty < row1; ty += kTile) {
    const int ny = std::min(kTile, row1 - ty);
    for (int tx = roi.x0; tx < roi.x1; tx += kTile) {
      const int nx = std::min(kTile, roi.x1 - tx);
      bool traced = false;
      for (int p = 0; p < prepared.parts && !traced; ++p)
        traced = parts[p].x0 < tx + nx && tx < parts[p].x1 && parts[p].y0 < ty + ny && ty < parts[p].y1;
      if (!traced) {
        for (int j = 0; j < ny; ++j) {
          const std::size_t at = static_cast<std::size_t>(ty + j - roi.y0) * aw + (tx - roi.x0);
          std::fill_n(labels + at, nx, kBackgroundLabel);
          std::fill_n(depth + at, nx, 0.0f);
        }
        continue;
      }
      v4f tile_x;
      for (int c = 0; c < kTile; ++c)
        tile_x[c] = xs[std::min(c, nx - 1) + tx - roi.x0];   // lanes past the edge repeat it, invalid
      for (int cy = 0; cy < kTile; ++cy) {
        const int i = cy * kTile;
        store(ray_x + i, tile_x);
        store(ray_y + i, ys[std::min(cy, ny - 1) + ty - roi.y0] - v4f{});
        store(packet.hit.geomID + i, v4i{} - 1);
        store(packet.hit.u + i, v4f{});   // label bits 0: background
        for (int cx = 0; cx < kTile; ++cx) {
          const bool in = cx < nx && cy < ny;
          valid[i + cx] = in ? -1 : 0;
          packet.ray.tfar[i + cx] = in ? std::numeric_limits<float>::infinity() : 0.0f;
        }
      }
      rtcIntersect16(valid, w.scene, &context, &packet);
      for (int cy = 0; cy < ny; ++cy) {
        const std::size_t row = static_cast<std::size_t>(ty + cy - roi.y0) * aw + (tx - roi.x0);
        const int i = cy * kTile;
        const v4i hit = load<v4i>(packet.hit.geomID + i) != static_cast<std::int32_t>(RTC_INVALID_GEOMETRY_ID);
        const v4i label = hit & load<v4i>(packet.hit.u + i);
        const v4i t = hit & load<v4i>(packet.ray.tfar + i);   // depth 0 for background
        std::memcpy(labels + row, &label, sizeof(std::uint32_t) * nx);
        std::memcpy(depth + row, &t, sizeof(float) * nx);
      }
    }
  }
}

// A layer is formed only where its shared parts are at least this share of an item's traced
// area (the parts' bounds), and the cached images of one batch stay within kMaxLayerPixels.
constexpr double kMinSharedShare = 0.5;
constexpr std::size_t kMaxLayerPixels = std::size_t{1} << 23;   // 64 MiB of labels and depth

// A run of items of one view that pose the parts in `parts` bit for bit alike.
struct SharedLayer {
  std::size_t first_item = 0;   // any member: the shared parts are traced with its instances
  std::uint64_t parts = 0;
  Roi roi;                      // the union of the members' ROIs
  std::size_t offset = 0;       // into the cached images
};

// The parts (bits) that items a and b pose alike: the same transform, bounds, footprint and box.
std::uint64_t same_parts(const PreparedBatch& prepared, std::size_t a, std::size_t b) {
  const auto P = static_cast<std::size_t>(prepared.parts);
  std::uint64_t same = 0;
  for (std::size_t p = 0; p < P; ++p) {
    const std::size_t ia = a * P + p, ib = b * P + p;
    if (std::memcmp(&prepared.instances[ia], &prepared.instances[ib], sizeof(PartInstance)) == 0 &&
        std::memcmp(&prepared.footprints[ia], &prepared.footprints[ib], sizeof(Footprint)) == 0 &&
        std::memcmp(&prepared.boxes[ia], &prepared.boxes[ib], sizeof(CameraBox)) == 0)
      same |= std::uint64_t{1} << p;
  }
  return same;
}

// The screen area of the bounds of an item's parts in `parts`: what tracing them costs, roughly.
double bounds_area(const PreparedBatch& prepared, std::size_t item, std::uint64_t parts) {
  double area = 0;
  for (int p = 0; p < prepared.parts; ++p) {
    const PartInstance& part = prepared.instances[item * static_cast<std::size_t>(prepared.parts) + p];
    if (((parts >> p) & 1u) != 0 && part.x0 < part.x1 && part.y0 < part.y1)
      area += static_cast<double>(part.x1 - part.x0) * static_cast<double>(part.y1 - part.y0);
  }
  return area;
}

Roi union_of(const Roi& a, const Roi& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

int checked_threads(int threads) {
  if (threads < 0) throw Error(fmt::format("embree renderer: threads must be >= 0, got {}", threads));
  return threads > 0 ? threads : tbb::task_arena::automatic;
}

class EmbreeRenderer final : public Renderer {
public:
  explicit EmbreeRenderer(const RendererOptions& options) : arena_(checked_threads(options.threads)) {
    device_ = rtcNewDevice("verbose=0");
    if (device_ == nullptr)
      throw Error(fmt::format("embree renderer: cannot create the Embree device (error {})",
                              static_cast<int>(rtcGetDeviceError(nullptr))));
    rtcSetDeviceErrorFunction(device_, &EmbreeRenderer::on_error, this);
    threads_ = arena_.max_concurrency();
  }
  ~EmbreeRenderer() override {
    workers_.clear();
    rtcReleaseDevice(device_);
  }

  std::string_view backend() const override { return "embree"; }
  std::string device() const override {
    return fmt::format("Embree {} on {} CPU thread{}", RTC_VERSION_STRING, threads_, threads_ == 1 ? "" : "s");
  }

  void render(const BatchRequest& request, BatchResult& result) override {
    arena_.execute([&] { render_in_arena(request, result); });
    std::lock_guard lock(error_mutex_);
    if (!error_.empty()) {
      const std::string message = std::move(error_);
      error_.clear();
      throw Error(message);
    }
  }

private:
  static void on_error(void* self, RTCError code, const char* message) {
    auto* renderer = static_cast<EmbreeRenderer*>(self);
    std::lock_guard lock(renderer->error_mutex_);
    if (renderer->error_.empty())
      renderer->error_ = fmt::format("embree renderer: Embree error {}: {}", static_cast<int>(code),
                                     message != nullptr ? message : "(no message)");
  }

  WorkerScratch& worker() {
    auto& slot = workers_.local();
    if (!slot) slot = std::make_unique<WorkerScratch>(device_);
    return *slot;
  }

  // Fills w.xs and w.ys with the pixel ray coordinates of `roi`'s columns and rows in view v.
  void ray_tables(WorkerScratch& w, int v, const Roi& roi) const {
    const ViewParams& view = prepared_.view(v);
    w.xs.resize(static_cast<std::size_t>(roi.width()));
    w.ys.resize(static_cast<std::size_t>(roi.height()));
    for (int x = roi.x0; x < roi.x1; ++x) w.xs[x - roi.x0] = (static_cast<float>(x) * view.scale_x) + view.offset_x;
    for (int y = roi.y0; y < roi.y1; ++y) w.ys[y - roi.y0] = (static_cast<float>(y) * view.scale_y) + view.offset_y;
  }

  // Groups each view's consecutive items into shared layers (layers_, layer_of_).
  void find_layers() {
    const int V = prepared_.views, H = prepared_.hypotheses;
    layers_.clear();
    layer_of_.assign(static_cast<std::size_t>(H) * V, -1);
    std::size_t pixels = 0;
    const auto close = [&](SharedLayer& layer, int v, int h0, int h1) {   // members h0..h1-1
      for (int h = h0; h < h1; ++h) layer.roi = union_of(layer.roi, prepared_.rois[static_cast<std::size_t>(h) * V + v]);
      if (layer.roi.empty() || pixels + layer.roi.area() > kMaxLayerPixels) return;
      layer.offset = pixels;
      pixels += layer.roi.area();
      for (int h = h0; h < h1; ++h) layer_of_[static_cast<std::size_t>(h) * V + v] = static_cast<int>(layers_.size());
      layers_.push_back(layer);
      result_->layered_items += h1 - h0;
    };
    for (int v = 0; v < V; ++v) {
      int first = 0;   // the run so far: items first..h-1
      SharedLayer layer;
      for (int h = 1; h < H; ++h) {
        const std::size_t ref = static_cast<std::size_t>(first) * V + v, item = static_cast<std::size_t>(h) * V + v;
        const std::uint64_t same = same_parts(prepared_, ref, item);
        if (h - first >= 2 && (same & layer.parts) == layer.parts) continue;   // joins the layer
        if (h - first >= 2) close(layer, v, first, h);
        const double all = bounds_area(prepared_, item, ~std::uint64_t{0});
        if (h - first == 1 && all > 0 && bounds_area(prepared_, item, same) >= kMinSharedShare * all) {
          layer = SharedLayer{ref, same, Roi{}, 0};   // a pair: the layer starts
          continue;
        }
        first = h;
      }
      if (H - first >= 2) close(layer, v, first, H);
    }
    if (layer_labels_.size() < pixels) {
      layer_labels_.resize(pixels);
      layer_depth_.resize(pixels);
    }
  }

  // Traces a layer's shared parts into its cached images.
  void render_layer(WorkerScratch& w, const SharedLayer& layer) {
    const auto t0 = Clock::now();
    const int v = static_cast<int>(layer.first_item % static_cast<std::size_t>(prepared_.views));
    ray_tables(w, v, layer.roi);
    span_tracer::Job job{&prepared_, constants_.data(), layer.first_item, layer.roi, layer.roi.y0, layer.roi.y1,
                         w.xs.data(), w.ys.data(), layer_labels_.data() + layer.offset,
                         layer_depth_.data() + layer.offset};
    job.parts = layer.parts;
    w.span_caster(job, prepared_.view(v).orthographic == 0);
    w.render_s += std::chrono::duration<double>(Clock::now() - t0).count();
  }

  // Item `item` of `layer`: its ROI of the cached images, then its own parts traced over them.
  void trace_over_layer(WorkerScratch& w, const SharedLayer& layer, std::size_t item, const Roi& roi) {
    const int lw = layer.roi.width(), aw = roi.width();
    for (int y = roi.y0; y < roi.y1; ++y) {
      const std::size_t from = layer.offset + static_cast<std::size_t>(y - layer.roi.y0) * lw + (roi.x0 - layer.roi.x0);
      const std::size_t to = static_cast<std::size_t>(y - roi.y0) * aw;
      std::copy_n(layer_labels_.data() + from, aw, w.labels.data() + to);
      std::copy_n(layer_depth_.data() + from, aw, w.depth.data() + to);
    }
    const std::uint64_t own = ~layer.parts;
    int y0 = roi.y1, y1 = roi.y0;   // the rows its own parts may cover
    for (int p = 0; p < prepared_.parts; ++p) {
      const PartInstance& part = prepared_.instances[item * static_cast<std::size_t>(prepared_.parts) + p];
      if (((own >> p) & 1u) == 0 || !(part.x0 < part.x1 && part.y0 < part.y1)) continue;
      y0 = std::min(y0, std::max(part.y0, roi.y0));
      y1 = std::max(y1, std::min(part.y1, roi.y1));
    }
    if (y0 >= y1) return;
    span_tracer::Job job{&prepared_, constants_.data(), item, roi, y0, y1, w.xs.data(), w.ys.data(),
                         w.labels.data(), w.depth.data()};
    job.parts = own;
    job.over = true;
    w.span_caster(job, prepared_.view(static_cast<int>(item % static_cast<std::size_t>(prepared_.views))).orthographic == 0);
  }

  void render_item(WorkerScratch& w, int h, int v, bool parallel_rows) {
    const std::size_t item = static_cast<std::size_t>(h) * prepared_.views + v;
    const Roi& roi = prepared_.rois[item];
    const auto t0 = Clock::now();
    const std::size_t area = roi.area();
    if (w.labels.size() < area) {
      w.labels.resize(area);
      w.depth.resize(area);
    }
    const int layer = layer_of_.empty() ? -1 : layer_of_[item];
    if (area > 0 && layer >= 0) {
      ray_tables(w, v, roi);
      trace_over_layer(w, layers_[static_cast<std::size_t>(layer)], item, roi);
    } else if (area > 0) {
      const ViewParams& view = prepared_.view(v);
      const bool perspective = view.orthographic == 0;
      const bool direct = prepared_.parts <= kMaxDirectParts;
      if (!direct) w.bind(prepared_, constants_.data(), item, perspective);
      ray_tables(w, v, roi);
      const auto trace = [&](int y0, int y1) {
        if (direct)
          w.span_caster({&prepared_, constants_.data(), item, roi, y0, y1, w.xs.data(), w.ys.data(), w.labels.data(),
                         w.depth.data()},
                        perspective);
        else
          trace_rows(w, prepared_, item, view, roi, y0, y1, w.xs.data(), w.ys.data(), w.labels.data(),
                     w.depth.data());
      };
      if (parallel_rows) {
        const int rows = direct ? span_tracer::kBand : kTile;
        const int bands = (roi.height() + rows - 1) / rows;
        tbb::parallel_for(0, bands, [&](int band) {
          const int y0 = roi.y0 + band * rows;
          trace(y0, std::min(y0 + rows, roi.y1));
        });
      } else {
        trace(roi.y0, roi.y1);
      }
    }
    const auto t1 = Clock::now();
    render_detail::reduce_item(plan_, h, v, roi, w.labels.data(), w.depth.data(), w.reduction, *result_);
    w.render_s += std::chrono::duration<double>(t1 - t0).count();
    w.reduce_s += std::chrono::duration<double>(Clock::now() - t1).count();
  }

  void render_in_arena(const BatchRequest& request, BatchResult& result) {
    const auto t0 = Clock::now();
    prepare_batch(request, prepared_);
    plan_.setup(request, prepared_);
    constants_.resize(prepared_.primitives.size());
    for (std::size_t p = 0; p < constants_.size(); ++p) constants_[p] = simd::primitive_constants(prepared_.primitives[p]);
    render_detail::prepare_result(plan_, backend(), device(), result);
    result_ = &result;
    for (auto& slot : workers_)
      if (slot) slot->render_s = slot->reduce_s = 0;
    const auto t1 = Clock::now();

    const int V = prepared_.views;
    const int items = prepared_.hypotheses * V;
    layer_of_.clear();
    if (items >= 2 * threads_) {
      if (prepared_.parts <= kMaxDirectParts) {
        find_layers();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, layers_.size(), 1),
                          [&](const tbb::blocked_range<std::size_t>& range) {
                            WorkerScratch& w = worker();
                            for (std::size_t i = range.begin(); i < range.end(); ++i) render_layer(w, layers_[i]);
                          });
      }
      // Items in parallel; isolation keeps a worker waiting inside Embree from picking up a
      // second item that would reuse its scratch.
      tbb::parallel_for(tbb::blocked_range<int>(0, items, 1), [&](const tbb::blocked_range<int>& range) {
        tbb::this_task_arena::isolate([&] {
          WorkerScratch& w = worker();
          for (int i = range.begin(); i < range.end(); ++i) {
            w.reduction.reserve(plan_.groups);
            render_item(w, i / V, i % V, false);
          }
        });
      });
    } else {
      // Few items (e.g. one pose for `hypotrack render`): rows of each item in parallel.
      WorkerScratch& w = worker();
      w.reduction.reserve(plan_.groups);
      for (int i = 0; i < items; ++i) render_item(w, i / V, i % V, true);
    }
    const double wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
    double render_s = 0, reduce_s = 0;
    for (auto& slot : workers_)
      if (slot) render_s += slot->render_s, reduce_s += slot->reduce_s;
    const double total = render_s + reduce_s;
    // Wall time of the parallel phase, split in the ratio of the workers' time in each stage.
    result.stages.upload_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    result.stages.render_ms = total > 0 ? wall_ms * render_s / total : wall_ms;
    result.stages.reduce_ms = total > 0 ? wall_ms * reduce_s / total : 0.0;
    result_ = nullptr;
  }

  RTCDevice device_ = nullptr;
  tbb::task_arena arena_;
  int threads_ = 1;
  tbb::enumerable_thread_specific<std::unique_ptr<WorkerScratch>> workers_;
  PreparedBatch prepared_;
  std::vector<simd::PrimitiveConstants> constants_;   // [part]
  std::vector<SharedLayer> layers_;
  std::vector<int> layer_of_;                         // [item]: its layer, or -1; empty: no layers
  std::vector<std::uint32_t> layer_labels_;           // the layers' cached images
  std::vector<float> layer_depth_;
  render_detail::ReductionPlan plan_;
  BatchResult* result_ = nullptr;
  std::mutex error_mutex_;
  std::string error_;
};

}  // namespace

std::unique_ptr<Renderer> make_embree_renderer(const RendererOptions& options) {
  return std::make_unique<EmbreeRenderer>(options);
}

}  // namespace hypotrack
