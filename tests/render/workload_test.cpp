// The benchmark workload: real poses perturbed around the true one, the body framed in every
// view, observations and reference histograms built from a real frame.
#include "hypotrack/render/workload.hpp"

#include <gtest/gtest.h>

#include <set>

#include "hypotrack/render/throughput.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

class WorkloadTest : public ::testing::Test {
protected:
  void SetUp() override {
    bvh = read_bvh(default_motion_path());
    body = build_body_model(bvh.skeleton);
    RendererOptions options;
    options.backend = "embree";
    renderer = make_renderer(options);
  }
  BvhFile bvh;
  BodyModel body;
  std::unique_ptr<Renderer> renderer;
};

TEST_F(WorkloadTest, TwentyGroupsCoverEveryRegion) {
  const RegionGroups groups = benchmark_groups(body);
  EXPECT_EQ(groups.group_count, 20);
  ASSERT_EQ(static_cast<int>(groups.group_of.size()), body.atomic_region_count());
  std::set<int> used(groups.group_of.begin(), groups.group_of.end());
  EXPECT_EQ(static_cast<int>(used.size()), 20);
  EXPECT_FALSE(used.count(kNoGroup));
}

TEST_F(WorkloadTest, BodyFillsAboutEightyPercentOfTheHeightInEveryView) {
  WorkloadOptions options;
  options.width = 160;
  options.height = 120;
  options.views = 4;
  options.hypotheses = 8;
  Workload workload(bvh, body, options, *renderer);
  BatchRequest request = workload.request(1);
  BatchResult result;
  renderer->render(request, result);
  for (int v = 0; v < 4; ++v) {
    const Roi& roi = result.rois[result.index(0, v)];
    SCOPED_TRACE(v);
    EXPECT_GT(roi.height(), 0.70 * 120);
    EXPECT_LT(roi.height(), 0.95 * 120);
    EXPECT_GT(result.silhouettes[result.index(0, v)].model_pixels, 500u);
  }
}

TEST_F(WorkloadTest, TruePoseMatchesItsOwnReferenceBetterThanPerturbedOnes) {
  WorkloadOptions options;
  options.hypotheses = 16;
  options.sigma_deg = 8.0;
  Workload workload(bvh, body, options, *renderer);
  BatchResult result;
  renderer->render(workload.request(), result);
  // Foreground overlap of the true pose (hypothesis 0) beats the mean of the perturbed ones.
  auto fg_fraction = [&](int h) {
    const auto& s = result.silhouettes[result.index(h, 0)];
    return static_cast<double>(s.fg_sum) / (255.0 * s.model_pixels);
  };
  double perturbed = 0;
  for (int h = 1; h < 16; ++h) perturbed += fg_fraction(h) / 15.0;
  EXPECT_GT(fg_fraction(0), perturbed);
}

TEST_F(WorkloadTest, PrefixRequestsAndThroughputCounts) {
  WorkloadOptions options;
  options.width = 64;
  options.height = 48;
  options.hypotheses = 12;
  Workload workload(bvh, body, options, *renderer);
  EXPECT_EQ(workload.request(5).hypotheses, 5);
  EXPECT_EQ(workload.request(5).poses.size(), 5u * bvh.skeleton.channel_count);
  ThroughputOptions topt;
  topt.hypotheses = 12;
  topt.repeat = 1;
  topt.timed_hypotheses = 4;
  const Throughput t = measure_throughput(*renderer, workload, topt);
  EXPECT_EQ(t.timed_hypotheses, 4);
  EXPECT_GT(t.hyp_per_s, 0);
  EXPECT_GT(t.peak_mem_mb, 1);
}

TEST(WorkloadOptionsTest, RejectsNonsense) {
  WorkloadOptions options;
  options.views = 0;
  EXPECT_THROW(options.validate(), Error);
  options = {};
  options.fill = 1.5;
  EXPECT_THROW(options.validate(), Error);
}

}  // namespace
}  // namespace hypotrack
