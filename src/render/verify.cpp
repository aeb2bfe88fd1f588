// hypotrack verify: the Vulkan renderer against the Embree reference on random batches of real
// poses (docs/vulkan.md, "Verification").
#include "hypotrack/render/verify.hpp"

#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <random>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack {
namespace {

std::uint64_t abs_diff(std::uint64_t a, std::uint64_t b) { return a > b ? a - b : b - a; }

// Dense region → group of a label, kNoGroup for background or a label the body does not have.
std::uint16_t group_of_label(const BodyModel& body, const RegionGroups& groups, std::uint32_t label) {
  if (label == kBackgroundLabel) return kNoGroup;
  const int part = label_part(label);
  if (part < 0 || part >= static_cast<int>(body.parts.size()) || label_region(label) >= region_count(body.parts[part]))
    return kNoGroup;
  return groups.group_of[body.region_base(part) + label_region(label)];
}

}  // namespace

void VerifyComparison::merge(const VerifyComparison& o) {
  items += o.items;
  pixels += o.pixels;
  disagreeing += o.disagreeing;
  label_agreement = pixels ? 1.0 - static_cast<double>(disagreeing) / static_cast<double>(pixels) : 1.0;
  boundary_only = boundary_only && o.boundary_only;
  depth_max_rel_err = std::max(depth_max_rel_err, o.depth_max_rel_err);
  histograms += o.histograms;
  histograms_exact += o.histograms_exact;
  hist_exact_fraction = histograms ? static_cast<double>(histograms_exact) / static_cast<double>(histograms) : 1.0;
  hist_exact_where_labels_agree = hist_exact_where_labels_agree && o.hist_exact_where_labels_agree;
  bc_max_abs_diff = std::max(bc_max_abs_diff, o.bc_max_abs_diff);
  bc_max_abs_diff_all = std::max(bc_max_abs_diff_all, o.bc_max_abs_diff_all);
  silhouette_max_abs_diff = std::max(silhouette_max_abs_diff, o.silhouette_max_abs_diff);
  silhouette_within_disagreement = silhouette_within_disagreement && o.silhouette_within_disagreement;
  group_pixels_exact_where_labels_agree = group_pixels_exact_where_labels_agree && o.group_pixels_exact_where_labels_agree;
  depth_differing += o.depth_differing;
  group_pixels_exact = group_pixels_exact && o.group_pixels_exact;
  if (!first_disagreement.any) first_disagreement = o.first_disagreement;
  score_items += o.score_items;
  score_silhouette_max_abs_diff = std::max(score_silhouette_max_abs_diff, o.score_silhouette_max_abs_diff);
  score_group_pixels_max_abs_diff = std::max(score_group_pixels_max_abs_diff, o.score_group_pixels_max_abs_diff);
  score_model_pixels_max_rel_diff = std::max(score_model_pixels_max_rel_diff, o.score_model_pixels_max_rel_diff);
  score_bc_max_abs_diff = std::max(score_bc_max_abs_diff, o.score_bc_max_abs_diff);
  score_bc_max_abs_diff_all = std::max(score_bc_max_abs_diff_all, o.score_bc_max_abs_diff_all);
}

bool VerifyComparison::meets_targets(bool strict) const {
  if (strict)
    return disagreeing == 0 && depth_differing == 0 && group_pixels_exact && histograms_exact == histograms &&
           silhouette_max_abs_diff == 0 && bc_max_abs_diff_all <= kStrictBcTolerance &&
           score_silhouette_max_abs_diff == 0 && score_group_pixels_max_abs_diff == 0 &&
           score_bc_max_abs_diff_all <= kStrictBcTolerance;
  return label_agreement >= 0.999 && boundary_only && depth_max_rel_err <= 1e-4 && hist_exact_where_labels_agree &&
         bc_max_abs_diff <= 1e-5 && silhouette_within_disagreement && group_pixels_exact_where_labels_agree &&
         score_model_pixels_max_rel_diff <= 1e-3 && score_bc_max_abs_diff <= 1e-5;
}

VerifyComparison compare_results(const BatchRequest& request, const BatchResult& ref, const BatchResult& test) {
  const BodyModel& body = *request.body;
  const RegionGroups default_groups = request.groups ? RegionGroups{} : groups_per_part(body);
  const RegionGroups& groups = request.groups ? *request.groups : default_groups;
  const int V = static_cast<int>(request.views.size());
  const std::size_t items = static_cast<std::size_t>(request.hypotheses) * V;
  const int G = groups.group_count;
  for (const BatchResult* r : {&ref, &test})
    if (r->labels.empty() || r->depth.empty() || r->silhouettes.size() != items ||
        r->group_pixels.size() != items * G || r->bhattacharyya.size() != items * G)
      throw Error("verify: results must come from the same request, with labels and depth asked for");
  const bool with_hist = !ref.histograms.empty() && !test.histograms.empty();

  VerifyComparison out;
  std::vector<char> touched(G);
  for (std::size_t item = 0; item < items; ++item) {
    const Camera& cam = request.views[item % V];
    const int W = cam.width, H = cam.height;
    const std::uint32_t* la = ref.labels.data() + ref.image_offsets[item];
    const std::uint32_t* lb = test.labels.data() + test.image_offsets[item];
    const float* da = ref.depth.data() + ref.image_offsets[item];
    const float* db = test.depth.data() + test.image_offsets[item];
    std::fill(touched.begin(), touched.end(), 0);
    std::uint64_t d = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * W + x;
        const bool depth_differs = std::bit_cast<std::uint32_t>(da[i]) != std::bit_cast<std::uint32_t>(db[i]);
        if (depth_differs) ++out.depth_differing;
        if ((depth_differs || la[i] != lb[i]) && !out.first_disagreement.any)
          out.first_disagreement = {true, static_cast<int>(item / V), static_cast<int>(item % V), x, y, la[i], lb[i], da[i], db[i]};
        if (la[i] != lb[i]) {
          ++d;
          for (std::uint32_t l : {la[i], lb[i]})
            if (std::uint16_t g = group_of_label(body, groups, l); g != kNoGroup && g < G) touched[g] = 1;
          // Next to a label edge of the reference: some 8-neighbour carries another label.
          bool edge = false;
          for (int dy = -1; dy <= 1 && !edge; ++dy)
            for (int dx = -1; dx <= 1 && !edge; ++dx) {
              const int nx = x + dx, ny = y + dy;
              edge = nx >= 0 && ny >= 0 && nx < W && ny < H && la[static_cast<std::size_t>(ny) * W + nx] != la[i];
            }
          out.boundary_only = out.boundary_only && edge;
        } else if (la[i] != kBackgroundLabel) {
          out.depth_max_rel_err = std::max(out.depth_max_rel_err, std::abs(static_cast<double>(da[i]) - db[i]) / std::abs(static_cast<double>(da[i])));
        }
      }
    out.items += 1;
    out.pixels += static_cast<std::size_t>(W) * H;
    out.disagreeing += d;

    // A disagreeing pixel changes |V| by at most 1, the outline state of itself and its 4
    // neighbours, and each foreground / edge sum by at most 255 per pixel it changes.
    const SilhouetteStats& sa = ref.silhouettes[item];
    const SilhouetteStats& sb = test.silhouettes[item];
    const std::uint64_t diffs[5] = {abs_diff(sa.model_pixels, sb.model_pixels), abs_diff(sa.outline_pixels, sb.outline_pixels),
                                    abs_diff(sa.fg_sum, sb.fg_sum), abs_diff(sa.bg_sum, sb.bg_sum),
                                    abs_diff(sa.edge_sum, sb.edge_sum)};
    const std::uint64_t bounds[5] = {d, 5 * d, 255 * d, 255 * d, 255 * 5 * d};
    for (int k = 0; k < 5; ++k) {
      out.silhouette_max_abs_diff = std::max(out.silhouette_max_abs_diff, diffs[k]);
      out.silhouette_within_disagreement = out.silhouette_within_disagreement && diffs[k] <= bounds[k];
    }

    for (int g = 0; g < G; ++g) {
      const std::size_t ig = item * G + g;
      const bool pixels_equal = ref.group_pixels[ig] == test.group_pixels[ig];
      if (!pixels_equal) out.group_pixels_exact = false;
      if (!touched[g] && !pixels_equal) out.group_pixels_exact_where_labels_agree = false;
      bool hist_equal = pixels_equal;
      if (with_hist) {
        const auto* ha = ref.histograms.data() + ig * kColourBins;
        const auto* hb = test.histograms.data() + ig * kColourBins;
        hist_equal = std::equal(ha, ha + kColourBins, hb);
        out.histograms += 1;
        out.histograms_exact += hist_equal ? 1 : 0;
        if (!touched[g] && !hist_equal) out.hist_exact_where_labels_agree = false;
      }
      const double bc_diff = std::abs(static_cast<double>(ref.bhattacharyya[ig]) - test.bhattacharyya[ig]);
      out.bc_max_abs_diff_all = std::max(out.bc_max_abs_diff_all, bc_diff);
      if (hist_equal) out.bc_max_abs_diff = std::max(out.bc_max_abs_diff, bc_diff);
    }
  }
  out.label_agreement = out.pixels ? 1.0 - static_cast<double>(out.disagreeing) / static_cast<double>(out.pixels) : 1.0;
  out.hist_exact_fraction = out.histograms ? static_cast<double>(out.histograms_exact) / static_cast<double>(out.histograms) : 1.0;
  return out;
}

VerifyComparison compare_scores(const BatchRequest& request, const BatchResult& ref, const BatchResult& test) {
  const std::size_t items = static_cast<std::size_t>(request.hypotheses) * request.views.size();
  const std::size_t G = ref.groups > 0 ? static_cast<std::size_t>(ref.groups) : 0;
  for (const BatchResult* r : {&ref, &test})
    if (r->silhouettes.size() != items || r->group_pixels.size() != items * G || r->bhattacharyya.size() != items * G)
      throw Error("verify: scores must come from the same request");
  VerifyComparison out;
  out.score_items = items;
  for (std::size_t item = 0; item < items; ++item) {
    const SilhouetteStats& sa = ref.silhouettes[item];
    const SilhouetteStats& sb = test.silhouettes[item];
    for (const std::uint64_t d : {abs_diff(sa.model_pixels, sb.model_pixels), abs_diff(sa.outline_pixels, sb.outline_pixels),
                                  abs_diff(sa.fg_sum, sb.fg_sum), abs_diff(sa.bg_sum, sb.bg_sum),
                                  abs_diff(sa.edge_sum, sb.edge_sum)})
      out.score_silhouette_max_abs_diff = std::max(out.score_silhouette_max_abs_diff, d);
    const double model_diff = static_cast<double>(abs_diff(sa.model_pixels, sb.model_pixels));
    out.score_model_pixels_max_rel_diff =
        std::max(out.score_model_pixels_max_rel_diff, sa.model_pixels ? model_diff / sa.model_pixels : model_diff);
    for (std::size_t g = 0; g < G; ++g) {
      const std::size_t ig = item * G + g;
      const std::uint64_t pixels_diff = abs_diff(ref.group_pixels[ig], test.group_pixels[ig]);
      out.score_group_pixels_max_abs_diff = std::max(out.score_group_pixels_max_abs_diff, pixels_diff);
      const double bc_diff = std::abs(static_cast<double>(ref.bhattacharyya[ig]) - test.bhattacharyya[ig]);
      out.score_bc_max_abs_diff_all = std::max(out.score_bc_max_abs_diff_all, bc_diff);
      if (pixels_diff == 0) out.score_bc_max_abs_diff = std::max(out.score_bc_max_abs_diff, bc_diff);
    }
  }
  return out;
}

std::size_t VerifyOptions::effective_memory_budget() const {
  if (memory_budget) return memory_budget;
  return static_cast<std::size_t>(sysconf(_SC_PHYS_PAGES)) * static_cast<std::size_t>(sysconf(_SC_PAGESIZE)) / 4;
}

// Per view pixel: the scene's bin (2 bytes), foreground and edge images (1 each), and the
// Vulkan renderer's packed copy (4).
std::size_t VerifyOptions::fixed_bytes() const {
  return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * static_cast<std::size_t>(views) * 8;
}

// Per hypothesis, both backends' full-path results: labels and depth of every view pixel
// (8 bytes each) and the histograms of every group (1152 × 4 bytes).
std::size_t VerifyOptions::bytes_per_hypothesis() const {
  // One group per part unless --groups: at most 32 parts (the Vulkan kernel keeps them in a mask).
  const std::size_t groups_kept = static_cast<std::size_t>(groups > 0 ? groups : 32);
  const std::size_t image = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 8;
  return 2 * static_cast<std::size_t>(views) * (image + groups_kept * kColourBins * sizeof(std::uint32_t));
}

void VerifyOptions::validate() const {
  if (bvh.empty()) throw Error("verify: no BVH file given (--bvh)");
  if (batch < 1) throw Error(fmt::format("verify: --batch must be at least 1, got {}", batch));
  check_limit("verify: --batch", batch, kMaxHypotheses);
  if (views < 1 || views > kMaxViews) throw Error(fmt::format("verify: --views must be 1..{}, got {}", kMaxViews, views));
  if (width < 8 || height < 8 || width > 8192 || height > 8192)
    throw Error(fmt::format("verify: image size {}x{} must be 8..8192 on each side", width, height));
  if (!(sigma_deg >= 0.0) || !std::isfinite(sigma_deg))
    throw Error(fmt::format("verify: --sigma must be finite and non-negative, got {}", sigma_deg));
  if (groups < 0) throw Error(fmt::format("verify: --groups must be non-negative, got {}", groups));
  if (frame < 0) throw Error(fmt::format("verify: --frame must be non-negative, got {}", frame));
  if (reference != "embree" && reference != "naive")
    throw Error(fmt::format("verify: --reference must be embree or naive, got '{}'", reference));
  if (path != "full" && path != "scores" && path != "both")
    throw Error(fmt::format("verify: --path must be full, scores or both, got '{}'", path));
  const std::size_t budget = effective_memory_budget(), need = fixed_bytes() + bytes_per_hypothesis();
  if (need > budget)
    throw Error(fmt::format("verify: {} views at {}x{} need {} MiB for the images and one hypothesis, more than the "
                            "memory budget of {} MiB (--memory-budget, default a quarter of physical memory)",
                            views, width, height, need >> 20, budget >> 20));
}

VerifyScene make_verify_scene(const VerifyOptions& options) {
  options.validate();
  VerifyScene scene;
  scene.bvh = read_bvh(options.bvh);
  if (options.frame >= scene.bvh.motion.frame_count)
    throw Error(fmt::format("verify: --frame {} is out of range: {} has {} frames", options.frame,
                            options.bvh.string(), scene.bvh.motion.frame_count));
  const Skeleton& skeleton = scene.bvh.skeleton;
  scene.body = build_body_model(skeleton);
  std::mt19937_64 rng(options.seed);

  // Hypotheses: the frame with every rotation channel perturbed by N(0, σ) degrees.
  const std::span<const double> base = scene.bvh.motion.frame(options.frame);
  const std::size_t C = static_cast<std::size_t>(skeleton.channel_count);
  scene.poses.resize(static_cast<std::size_t>(options.batch) * C);
  std::normal_distribution<double> noise(0.0, options.sigma_deg);
  for (int h = 0; h < options.batch; ++h) {
    double* pose = scene.poses.data() + h * C;
    std::copy(base.begin(), base.end(), pose);
    for (const Joint& joint : skeleton.joints)
      for (std::size_t k = 0; k < joint.channels.size(); ++k)
        if (is_rotation(joint.channels[k]) && options.sigma_deg > 0.0) pose[joint.first_channel + k] += noise(rng);
  }

  // Cameras around the body, at its centre height, framing it over 80% of the image height.
  std::vector<glm::dmat4> world(skeleton.joints.size());
  forward_kinematics_metric(skeleton, base, world);
  glm::dvec3 lo(1e30), hi(-1e30);
  for (const glm::dmat4& m : world) {
    lo = glm::min(lo, glm::dvec3(m[3]));
    hi = glm::max(hi, glm::dvec3(m[3]));
  }
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double stature = (hi.y - lo.y) + 0.3;   // joints stop below the head top
  for (int v = 0; v < options.views; ++v) {
    const double angle = 0.3 + 2.0 * 3.14159265358979323846 * v / options.views;
    const glm::dvec3 eye = centre + 4.0 * glm::dvec3(std::sin(angle), 0.0, std::cos(angle));
    scene.cameras.push_back(look_at_camera(options.width, options.height, eye, centre, stature, 0.8));
    scene.cameras.back().name = fmt::format("verify{}", v);
  }

  // Observations: colour bins constant over random 4×4 blocks (so histograms have repeated
  // bins), random foreground and edge distances.
  const std::size_t N = static_cast<std::size_t>(options.width) * options.height;
  scene.bins.assign(options.views, std::vector<std::uint16_t>(N));
  scene.foreground.assign(options.views, std::vector<std::uint8_t>(N));
  scene.edges = scene.foreground;
  std::uniform_int_distribution<int> bin_dist(0, kColourBins - 1), byte_dist(0, 255);
  for (int v = 0; v < options.views; ++v) {
    const int bw = (options.width + 3) / 4;
    std::vector<std::uint16_t> blocks(static_cast<std::size_t>(bw) * ((options.height + 3) / 4));
    for (auto& b : blocks) b = static_cast<std::uint16_t>(bin_dist(rng));
    for (std::size_t i = 0; i < N; ++i) {
      const int x = static_cast<int>(i % options.width), y = static_cast<int>(i / options.width);
      scene.bins[v][i] = blocks[static_cast<std::size_t>(y / 4) * bw + x / 4];
      scene.foreground[v][i] = static_cast<std::uint8_t>(byte_dist(rng));
      scene.edges[v][i] = static_cast<std::uint8_t>(byte_dist(rng));
    }
  }
  for (int v = 0; v < options.views; ++v)
    scene.observations.push_back({options.width, options.height, scene.bins[v], scene.foreground[v], scene.edges[v]});

  scene.groups = groups_per_part(scene.body);
  if (options.groups > 0) {
    scene.groups.group_count = options.groups;
    for (std::size_t r = 0; r < scene.groups.group_of.size(); ++r) {
      const int g = static_cast<int>(r % (options.groups + 1));
      scene.groups.group_of[r] = g == options.groups ? kNoGroup : static_cast<std::uint16_t>(g);
    }
  }
  scene.reference.resize(static_cast<std::size_t>(scene.groups.group_count) * kColourBins);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int g = 0; g < scene.groups.group_count; ++g) {
    float* h = scene.reference.data() + static_cast<std::size_t>(g) * kColourBins;
    double sum = 0.0;
    for (int b = 0; b < kColourBins; ++b) {
      const float u = unit(rng);
      h[b] = u * u * u * u;   // peaky, like a real colour distribution
      sum += h[b];
    }
    for (int b = 0; b < kColourBins; ++b) h[b] = static_cast<float>(h[b] / sum);
  }
  return scene;
}

BatchRequest VerifyScene::request(int first, int count, bool full) const {
  const std::size_t C = static_cast<std::size_t>(bvh.skeleton.channel_count);
  BatchRequest r;
  r.skeleton = &bvh.skeleton;
  r.body = &body;
  r.hypotheses = count;
  r.poses = std::span<const double>(poses.data() + static_cast<std::size_t>(first) * C, static_cast<std::size_t>(count) * C);
  r.views = cameras;
  r.observations = observations;
  r.groups = &groups;
  r.reference = reference;
  r.outputs = {full, full, full};
  return r;
}

VerifyReport run_verify(const VerifyOptions& options) {
  const VerifyScene scene = make_verify_scene(options);
  RendererOptions vk_options;
  vk_options.backend = "vulkan";
  vk_options.device = options.device;
  vk_options.validation = options.validation;
  VulkanOptions vulkan;
  vulkan.max_chunk_items = options.max_chunk_items;
  auto test = make_vulkan_renderer(vk_options, vulkan);
  RendererOptions ref_options;
  ref_options.backend = options.reference;
  auto reference_renderer = make_renderer(ref_options);

  // Both backends' full-frame results: as many hypotheses per call as the memory budget
  // allows, and at most 64 MiB of them.
  const std::size_t per_hypothesis = options.bytes_per_hypothesis();
  const std::size_t room = std::min(options.effective_memory_budget() - options.fixed_bytes(), std::size_t{64} << 20);
  int per_call = static_cast<int>(std::clamp<std::size_t>(room / per_hypothesis, 1, static_cast<std::size_t>(options.batch)));
  if (options.hypotheses_per_call > 0) per_call = std::min(per_call, options.hypotheses_per_call);
  VerifyReport report;
  BatchResult a, b;
  auto timed = [&](const BatchRequest& request) {
    auto t0 = std::chrono::steady_clock::now();
    reference_renderer->render(request, a);
    auto t1 = std::chrono::steady_clock::now();
    test->render(request, b);
    auto t2 = std::chrono::steady_clock::now();
    report.reference_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    report.test_ms += std::chrono::duration<double, std::milli>(t2 - t1).count();
  };
  for (int h0 = 0; h0 < options.batch; h0 += per_call) {
    const int count = std::min(per_call, options.batch - h0);
    if (options.full_path()) {
      const BatchRequest request = scene.request(h0, count, true);
      timed(request);
      VerifyComparison c = compare_results(request, a, b);
      c.first_disagreement.hypothesis += h0;
      report.comparison.merge(c);
    }
    if (options.scores_path()) {
      const BatchRequest request = scene.request(h0, count, false);
      timed(request);
      report.comparison.merge(compare_scores(request, a, b));
    }
  }
  report.backend = b.backend;
  report.device = b.device;
  report.reference_backend = a.backend;
  report.reference_device = a.device;
  report.validation_messages = test->validation_messages();
  if (const auto kernel = vulkan_kernel_info(*test); kernel && b.backend == "vulkan")
    report.reductions = kernel->host_reductions ? "host" : "kernel";
  return report;
}

}  // namespace hypotrack
