// Embree against the naive reference on real poses, determinism across thread counts, the
// conservative screen bounds, and bad requests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>

#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/util/error.hpp"
#include "render/expect_same_results.hpp"
#include "render/render_fixtures.hpp"

namespace hypotrack {
namespace {

BatchResult render_with(const std::string& backend, const BatchRequest& request, int threads = 0) {
  RendererOptions options;
  options.backend = backend;
  options.threads = threads;
  BatchResult result;
  make_renderer(options)->render(request, result);
  return result;
}

TEST(RenderBackends, EmbreeEqualsNaiveOnRealPoses) {
  const test::RealBatch batch(12, 2, 96, 72, 3);
  BatchRequest request = batch.request();
  request.outputs = {true, true, true};
  const BatchResult embree = render_with("embree", request);
  const BatchResult naive = render_with("naive", request);
  EXPECT_EQ(embree.backend, "embree");
  EXPECT_EQ(naive.backend, "naive");
  test::expect_same_results(embree, naive);
  std::uint64_t pixels = 0;
  for (const auto& s : embree.silhouettes) pixels += s.model_pixels;
  EXPECT_GT(pixels, 12u * 2u * 150u);
}

// Above 64 parts the Embree backend builds a BVH per item and traces every tile through
// rtcIntersect16 instead of the per-band candidate masks: five copies of the body, each moved
// a little, so that copies overlap and tie.
TEST(RenderBackends, EmbreeEqualsNaiveWithMoreThan64Parts) {
  test::RealBatch batch(3, 2, 96, 72, 4);
  const std::vector<Part> parts = batch.body.parts;
  for (int copy = 1; copy < 5; ++copy)
    for (Part part : parts) {
      part.offset = glm::translate(glm::dmat4(1.0), glm::dvec3(0.01 * copy, 0.0, 0.0)) * part.offset;
      batch.body.parts.push_back(part);
    }
  ASSERT_GT(batch.body.parts.size(), 64u);
  BatchRequest request = batch.request();
  request.groups = nullptr;   // one group per part
  request.reference = {};
  request.outputs = {true, true, true};
  const BatchResult embree = render_with("embree", request);
  test::expect_same_results(embree, render_with("naive", request));
  std::uint64_t far_copy_pixels = 0;   // the last copy wins some pixels
  for (const std::uint32_t label : embree.labels) far_copy_pixels += label_part(label) >= 60 ? 1 : 0;
  EXPECT_GT(far_copy_pixels, 0u);
}

TEST(RenderBackends, DeterministicForAnyThreadCount) {
  const test::RealBatch batch(40, 1, 80, 60, 5);
  BatchRequest request = batch.request();
  request.outputs = {true, true, false};
  const BatchResult one = render_with("embree", request, 1);
  test::expect_same_results(one, render_with("embree", request, 2));
  test::expect_same_results(one, render_with("embree", request, 3));
  // A single item takes the rows-in-parallel path; it must agree with the batched result.
  BatchRequest single = request;
  single.hypotheses = 1;
  single.poses = request.poses.subspan(static_cast<std::size_t>(7) * batch.bvh.skeleton.channel_count,
                                       static_cast<std::size_t>(batch.bvh.skeleton.channel_count));
  const BatchResult alone = render_with("embree", single, 2);
  EXPECT_EQ(alone.silhouettes[0], one.silhouettes[7]);
  EXPECT_TRUE(std::equal(alone.labels.begin(), alone.labels.end(), one.labels.begin() + one.image_offsets[7]));
  // A renderer reused for a second, smaller request gives what a fresh one gives.
  auto renderer = make_renderer(test::options("embree"));
  BatchResult reused;
  renderer->render(request, reused);
  renderer->render(single, reused);
  test::expect_same_results(reused, alone);
}

// A coarse-to-fine level or a central difference moves one limb or joint: consecutive items share
// the other parts bit for bit, and the Embree backend traces those once per view (shared layers).
// Runs that move the left elbow, pairs that move the right knee (as central differences come),
// a moved root that ends a run, a run about that moved pose, and whole poses that share nothing:
// every output must be the naive reference's, bit for bit, and the runs must have used layers.
TEST(RenderBackends, EmbreeSharedLayersEqualNaive) {
  test::RealBatch batch(16, 3, 120, 90, 11);
  const Skeleton& skeleton = batch.bvh.skeleton;
  const auto C = static_cast<std::size_t>(skeleton.channel_count);
  const auto joint = [&](const std::string& name) {
    for (const Joint& j : skeleton.joints)
      if (j.name == name) return j;
    ADD_FAILURE() << "no joint " << name;
    return skeleton.joints.front();
  };
  const Joint elbow = joint("LeftElbow"), knee = joint("RightKnee"), shoulder = joint("LeftShoulder");
  std::vector<double>& poses = batch.poses;
  const auto set_from = [&](int h, int base, const Joint& moved, double degrees) {
    std::copy_n(poses.begin() + static_cast<std::ptrdiff_t>(base * C), C, poses.begin() + static_cast<std::ptrdiff_t>(h * C));
    for (std::size_t c = 0; c < moved.channels.size(); ++c)
      poses[h * C + static_cast<std::size_t>(moved.first_channel) + c] += degrees * static_cast<double>(c + 1);
  };
  for (int h = 1; h <= 5; ++h) set_from(h, 0, elbow, 6.0 * h);
  for (int h = 6; h <= 9; ++h) set_from(h, 0, knee, h % 2 == 0 ? 4.0 : -4.0);
  poses[10 * C] += 0.05;   // hypothesis 10: the root moved, a whole pose of its own
  for (int h = 11; h <= 13; ++h) set_from(h, 10, shoulder, 5.0 * (h - 10));
  // 14 and 15 keep their own perturbed poses.
  BatchRequest request = batch.request();
  request.outputs = {true, true, true};
  const BatchResult embree = render_with("embree", request, 2);
  test::expect_same_results(embree, render_with("naive", request));
  // 0–5, 6–9 and 10–13 (each needs its shared parts to be half the traced area) in each view.
  EXPECT_EQ(embree.layered_items, 3 * (6 + 4 + 4));
  // One thread, and the items alone (no layer), give the same.
  test::expect_same_results(embree, render_with("embree", request, 1));
  for (int h : {3, 8, 12}) {
    BatchRequest single = request;
    single.hypotheses = 1;
    single.poses = std::span<const double>(poses).subspan(static_cast<std::size_t>(h) * C, C);
    const BatchResult alone = render_with("embree", single, 1);
    EXPECT_EQ(alone.layered_items, 0);
    for (int v = 0; v < 3; ++v) {
      EXPECT_EQ(alone.silhouettes[static_cast<std::size_t>(v)], embree.silhouettes[embree.index(h, v)]) << h << " " << v;
      EXPECT_TRUE(std::equal(alone.bhattacharyya.begin() + v * alone.groups, alone.bhattacharyya.begin() + (v + 1) * alone.groups,
                             embree.bhattacharyya.begin() + static_cast<std::ptrdiff_t>(embree.index(h, v) * embree.groups)));
    }
  }
}

// Real poses in 3 views, their naive labels and the batch preparation, for the culling tests.
struct LabelledBatch {
  test::RealBatch batch{6, 3, 120, 90, 9};
  BatchResult naive;
  PreparedBatch prepared;

  LabelledBatch() {
    BatchRequest request = batch.request();
    request.outputs.labels = true;
    naive = render_with("naive", request);
    prepare_batch(request, prepared);
  }
};

TEST(RenderBackends, ScreenBoundsHoldEveryPixelOfTheirPart) {
  const LabelledBatch labelled;
  const auto& [batch, naive, prepared] = labelled;
  for (int h = 0; h < prepared.hypotheses; ++h)
    for (int v = 0; v < prepared.views; ++v) {
      const Camera& cam = batch.cameras[v];
      const std::uint32_t* labels = naive.labels.data() + naive.image_offsets[naive.index(h, v)];
      for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
          const std::uint32_t lab = labels[y * cam.width + x];
          if (lab == 0) continue;
          const PartInstance& inst = prepared.instance(h, v, label_part(lab));
          ASSERT_TRUE(x >= inst.x0 && x < inst.x1 && y >= inst.y0 && y < inst.y1) << "part " << label_part(lab);
        }
    }
}

// Footprints cull pixels in the Vulkan kernel: each must hold every pixel its part labels, and
// be tighter than the bounds overall (slanted limbs), never wider.
TEST(RenderBackends, FootprintsHoldEveryPixelOfTheirPartWithinTheBounds) {
  const LabelledBatch labelled;
  const auto& [batch, naive, prepared] = labelled;
  double bounds_area = 0, span_area = 0;
  for (int h = 0; h < prepared.hypotheses; ++h)
    for (int v = 0; v < prepared.views; ++v) {
      const Camera& cam = batch.cameras[v];
      const std::uint32_t* labels = naive.labels.data() + naive.image_offsets[naive.index(h, v)];
      for (int p = 0; p < prepared.parts; ++p) {
        const PartInstance& inst = prepared.instance(h, v, p);
        const Footprint& footprint = prepared.footprints[(static_cast<std::size_t>(h) * prepared.views + v) * prepared.parts + p];
        for (int y = inst.y0; y < inst.y1; ++y) {
          int x0 = 0, x1 = 0;
          footprint_span(footprint, y, x0, x1);
          x0 = std::max(x0, inst.x0);
          x1 = std::min(x1, inst.x1);
          bounds_area += inst.x1 - inst.x0;
          span_area += std::max(x1 - x0, 0);
          for (int x = inst.x0; x < inst.x1; ++x) {
            const std::uint32_t lab = labels[y * cam.width + x];
            if (lab != 0 && label_part(lab) == p) {
              ASSERT_TRUE(x >= x0 && x < x1) << "part " << p << " pixel " << x << "," << y << " outside span [" << x0 << ", " << x1 << ")";
            }
          }
        }
      }
    }
  EXPECT_LT(span_area, 0.9 * bounds_area);
}

TEST(Footprints, SpanOfASquareCoversItsPixelCentresWithAPixelOfMargin) {
  Footprint square{};
  const float corners[4][2] = {{10, 20}, {30, 20}, {30, 40}, {10, 40}};
  for (int k = 0; k < 8; ++k) {
    square.xy[2 * k] = corners[std::min(k, 3)][0];
    square.xy[2 * k + 1] = corners[std::min(k, 3)][1];
  }
  int x0 = 0, x1 = 0;
  footprint_span(square, 25, x0, x1);
  EXPECT_EQ(x0, 10);   // pixel 10's centre 10.5 is inside, pixel 9's 9.5 is not
  EXPECT_EQ(x1, 30);   // pixel 29's centre 29.5 is inside, pixel 30's 30.5 is not
  footprint_span(square, 45, x0, x1);
  EXPECT_LE(x1, x0);   // a row below the square: nothing
}

TEST(RenderBackends, PartFramesMatchTheBodyModel) {
  const test::RealBatch batch(2, 1, 64, 48, 1);
  PreparedBatch prepared;
  prepare_batch(batch.request(), prepared);
  const Skeleton& sk = batch.bvh.skeleton;
  std::vector<glm::dmat4> parts(batch.body.parts.size());
  batch.body.part_transforms(sk, std::span<const double>(batch.poses).subspan(sk.channel_count, sk.channel_count), parts);
  const Camera& cam = batch.cameras[0];
  for (std::size_t p = 0; p < parts.size(); ++p) {
    // camera_to_part · (camera position of the part origin) = 0.
    const glm::dvec3 origin_cam = cam.to_camera(glm::dvec3(parts[p][3]));
    const float* m = prepared.instance(1, 0, static_cast<int>(p)).camera_to_part;
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(m[4 * r] * origin_cam.x + m[4 * r + 1] * origin_cam.y + m[4 * r + 2] * origin_cam.z + m[4 * r + 3], 0.0,
                  1e-5);
  }
}

class BadRequests : public ::testing::Test {
protected:
  void expect_error(const BatchRequest& request, const std::string& needle) {
    for (const char* backend : {"embree", "naive"}) {
      try {
        BatchResult result;
        make_renderer(test::options(backend))->render(request, result);
        ADD_FAILURE() << backend << ": no error for " << needle;
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << backend << ": " << e.what();
      }
    }
  }
  test::RealBatch batch{2, 1, 32, 24, 2};
};

TEST_F(BadRequests, AreRejectedWithClearReasons) {
  BatchRequest r = batch.request();
  r.hypotheses = 0;
  r.poses = {};
  expect_error(r, "empty batch");

  r = batch.request();
  std::vector<double> poses = batch.poses;
  poses[5] = std::numeric_limits<double>::quiet_NaN();
  r.poses = poses;
  expect_error(r, "hypothesis 0 has a non-finite value in channel 5");

  r = batch.request();
  r.poses = r.poses.subspan(1);
  expect_error(r, "pose values given");

  r = batch.request();
  r.views = {};
  r.observations = {};
  expect_error(r, "no views");

  r = batch.request();
  std::vector<ViewObservation> obs = batch.observations;
  obs[0].width = 31;
  r.observations = obs;
  expect_error(r, "is 31x24 but its camera is 32x24");

  r = batch.request();
  obs = batch.observations;
  obs[0].foreground = obs[0].foreground.subspan(1);
  r.observations = obs;
  expect_error(r, "foreground map has");

  r = batch.request();
  BodyModel body = batch.body;
  body.parts[3].bone = 999;
  r.body = &body;
  expect_error(r, "refers to joint 999");

  r = batch.request();
  RegionGroups groups = batch.groups;
  groups.group_of.pop_back();
  r.groups = &groups;
  expect_error(r, "group table has");

  r = batch.request();
  groups = batch.groups;
  groups.group_of[3] = 25;
  r.groups = &groups;
  expect_error(r, "region 3 maps to group 25");

  r = batch.request();
  r.reference = std::span<const float>(batch.reference).subspan(0, 10);
  expect_error(r, "reference histograms have 10 values");

  r = batch.request();
  r.body = nullptr;
  expect_error(r, "no body model");

  EXPECT_THROW(make_renderer(test::options("raytracer9000")), Error);
}

}  // namespace
}  // namespace hypotrack
