// The benchmark workload: real poses perturbed around the true one, the body framed in every
// view, observations and reference histograms built from a real frame.
#include "hypotrack/render/workload.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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

// request(n) is the first n hypotheses of the whole batch (all of it for 0 or more than the
// batch), over the same views; the throughput times and counts only the prefix it was told to.
TEST_F(WorkloadTest, PrefixRequestsAndThroughputCounts) {
  WorkloadOptions options;
  options.width = 64;
  options.height = 48;
  options.hypotheses = 12;
  Workload workload(bvh, body, options, *renderer);
  const auto channels = static_cast<std::size_t>(bvh.skeleton.channel_count);
  const BatchRequest all = workload.request();
  EXPECT_EQ(all.hypotheses, 12);
  ASSERT_EQ(all.poses.size(), 12u * channels);
  for (int n : {0, 12, 13}) EXPECT_EQ(workload.request(n).hypotheses, 12) << n;
  const BatchRequest prefix = workload.request(5);
  EXPECT_EQ(prefix.hypotheses, 5);
  ASSERT_EQ(prefix.poses.size(), 5u * channels);
  EXPECT_TRUE(std::equal(prefix.poses.begin(), prefix.poses.end(), all.poses.begin()));
  EXPECT_EQ(prefix.views.size(), all.views.size());
  EXPECT_EQ(prefix.observations.size(), all.observations.size());
  // Rendered, the prefix gives the first five hypotheses' results of the whole batch.
  BatchResult whole, first;
  renderer->render(all, whole);
  renderer->render(prefix, first);
  ASSERT_EQ(first.hypotheses, 5);
  ASSERT_EQ(first.views, whole.views);
  for (int h = 0; h < 5; ++h)
    for (int v = 0; v < first.views; ++v) {
      EXPECT_TRUE(first.silhouettes[first.index(h, v)] == whole.silhouettes[whole.index(h, v)]) << h << " " << v;
      EXPECT_GT(first.silhouettes[first.index(h, v)].model_pixels, 0u) << h << " " << v;
    }
  ASSERT_EQ(first.bhattacharyya.size(), static_cast<std::size_t>(5 * first.views * first.groups));
  EXPECT_TRUE(std::equal(first.bhattacharyya.begin(), first.bhattacharyya.end(), whole.bhattacharyya.begin()));

  ThroughputOptions topt;
  topt.hypotheses = 12;
  topt.repeat = 1;
  topt.timed_hypotheses = 4;
  const Throughput t = measure_throughput(*renderer, workload, topt);
  EXPECT_EQ(t.hypotheses, 12);
  EXPECT_EQ(t.timed_hypotheses, 4);
  EXPECT_EQ(t.result.hypotheses, 4);   // only the timed prefix was rendered
  EXPECT_EQ(t.backend, "embree");
  EXPECT_GT(t.seconds, 0);
  EXPECT_DOUBLE_EQ(t.hyp_per_s, 4 / t.seconds);
  EXPECT_GT(t.peak_mem_mb, 1);
  // No prefix, or one longer than the batch: the whole batch is timed.
  for (int timed : {0, 20}) {
    topt.timed_hypotheses = timed;
    const Throughput whole_batch = measure_throughput(*renderer, workload, topt);
    EXPECT_EQ(whole_batch.timed_hypotheses, 12) << timed;
    EXPECT_EQ(whole_batch.result.hypotheses, 12) << timed;
    EXPECT_DOUBLE_EQ(whole_batch.hyp_per_s, 12 / whole_batch.seconds) << timed;
  }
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
