// Reductions against independent references: OpenCV histograms and Bhattacharyya distance,
// and direct counts over the returned label images.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "render/render_fixtures.hpp"

namespace hypotrack {
namespace {

class Reductions : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    batch_ = new test::RealBatch(6, 2, 160, 120, 11);
    BatchRequest request = batch_->request();
    request.outputs = {true, true, true};
    auto renderer = make_renderer(test::options("embree"));
    result_ = new BatchResult;
    renderer->render(request, *result_);
  }
  static void TearDownTestSuite() {
    delete batch_;
    delete result_;
  }
  // Mask of the pixels of item i whose label maps to group g.
  static cv::Mat group_mask(std::size_t i, int g) {
    const Camera& cam = batch_->cameras[i % batch_->cameras.size()];
    cv::Mat mask(cam.height, cam.width, CV_8U, cv::Scalar(0));
    const std::uint32_t* labels = result_->labels.data() + result_->image_offsets[i];
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const std::uint32_t lab = labels[y * cam.width + x];
        if (lab != 0 && batch_->groups.group_of[batch_->body.dense_region(lab)] == g) mask.at<std::uint8_t>(y, x) = 255;
      }
    return mask;
  }
  static cv::Mat calc_hist(std::size_t i, const cv::Mat& mask) {
    const Camera& cam = batch_->cameras[i % batch_->cameras.size()];
    const cv::Mat bins(cam.height, cam.width, CV_16U,
                       const_cast<std::uint16_t*>(batch_->bins[i % batch_->cameras.size()].data()));
    const int channels[] = {0};
    const int sizes[] = {kColourBins};
    const float range[] = {0.0f, static_cast<float>(kColourBins)};
    const float* ranges[] = {range};
    cv::Mat hist;
    cv::calcHist(&bins, 1, channels, mask, hist, 1, sizes, ranges);
    return hist;  // CV_32F counts
  }
  static test::RealBatch* batch_;
  static BatchResult* result_;
};
test::RealBatch* Reductions::batch_ = nullptr;
BatchResult* Reductions::result_ = nullptr;

TEST_F(Reductions, HistogramsEqualOpenCvCalcHist) {
  int nonempty = 0;
  for (std::size_t i = 0; i < result_->silhouettes.size(); ++i) {
    for (int g = 0; g < result_->groups; ++g) {
      const cv::Mat mask = group_mask(i, g);
      const cv::Mat hist = calc_hist(i, mask);
      const std::uint32_t* ours = result_->histograms.data() + (i * result_->groups + g) * kColourBins;
      std::uint64_t total = 0;
      for (int b = 0; b < kColourBins; ++b) {
        ASSERT_EQ(ours[b], static_cast<std::uint32_t>(hist.at<float>(b))) << "item " << i << " group " << g << " bin " << b;
        total += ours[b];
      }
      EXPECT_EQ(total, result_->group_pixels[i * result_->groups + g]);
      EXPECT_EQ(total, static_cast<std::uint64_t>(cv::countNonZero(mask)));
      nonempty += total > 0;
    }
  }
  EXPECT_GT(nonempty, 40);  // the test sees real, populated groups
}

TEST_F(Reductions, BhattacharyyaAgreesWithOpenCv) {
  // cv::compareHist(HISTCMP_BHATTACHARYYA) = sqrt(1 − Σ √(h1·h2) / √(mean(h1)·mean(h2)·N²)); for two
  // histograms that each sum to 1 the root term is 1, so BC = 1 − d².
  int compared = 0;
  for (std::size_t i = 0; i < result_->silhouettes.size(); ++i) {
    for (int g = 0; g < result_->groups; ++g) {
      const float bc = result_->bhattacharyya[i * result_->groups + g];
      if (result_->group_pixels[i * result_->groups + g] == 0) {
        EXPECT_EQ(bc, 0.0f);
        continue;
      }
      cv::Mat hist = calc_hist(i, group_mask(i, g));
      cv::normalize(hist, hist, 1.0, 0.0, cv::NORM_L1);
      const cv::Mat ref(kColourBins, 1, CV_32F, batch_->reference.data() + static_cast<std::size_t>(g) * kColourBins);
      const double d = cv::compareHist(hist, ref, cv::HISTCMP_BHATTACHARYYA);
      EXPECT_NEAR(bc, 1.0 - d * d, 1e-5) << "item " << i << " group " << g;
      ++compared;
    }
  }
  EXPECT_GT(compared, 40);
}

TEST_F(Reductions, SilhouetteStatisticsMatchADirectCount) {
  for (std::size_t i = 0; i < result_->silhouettes.size(); ++i) {
    const std::size_t v = i % batch_->cameras.size();
    const Camera& cam = batch_->cameras[v];
    const std::uint32_t* labels = result_->labels.data() + result_->image_offsets[i];
    auto model = [&](int x, int y) {
      return x >= 0 && y >= 0 && x < cam.width && y < cam.height && labels[y * cam.width + x] != 0;
    };
    SilhouetteStats s;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        if (!model(x, y)) continue;
        const std::size_t p = static_cast<std::size_t>(y) * cam.width + x;
        ++s.model_pixels;
        s.fg_sum += batch_->foreground[v][p];
        s.bg_sum += 255 - batch_->foreground[v][p];
        if (!model(x - 1, y) || !model(x + 1, y) || !model(x, y - 1) || !model(x, y + 1)) {
          ++s.outline_pixels;
          s.edge_sum += batch_->edges[v][p];
        }
      }
    EXPECT_EQ(result_->silhouettes[i], s) << "item " << i;
    EXPECT_GT(s.model_pixels, 400u);  // a real body, not a speck
    // Depth is positive exactly on model pixels.
    const float* depth = result_->depth.data() + result_->image_offsets[i];
    for (int p = 0; p < cam.width * cam.height; ++p) ASSERT_EQ(labels[p] != 0, depth[p] > 0.0f);
    // The ROI holds every model pixel.
    const Roi& roi = result_->rois[i];
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        if (model(x, y)) {
          ASSERT_TRUE(x >= roi.x0 && x < roi.x1 && y >= roi.y0 && y < roi.y1);
        }
      }
    }
  }
}

TEST_F(Reductions, DefaultGroupsArePerPart) {
  const RegionGroups groups = groups_per_part(batch_->body);
  ASSERT_EQ(groups.group_count, static_cast<int>(batch_->body.parts.size()));
  ASSERT_EQ(static_cast<int>(groups.group_of.size()), batch_->body.atomic_region_count());
  for (std::size_t p = 0; p < batch_->body.parts.size(); ++p)
    EXPECT_EQ(groups.group_of[batch_->body.dense_region(make_label(static_cast<int>(p), 1))], p);
  // Without a table, group pixels are per-part pixel counts.
  BatchRequest request = batch_->request();
  request.groups = nullptr;
  request.reference = {};
  request.outputs.labels = true;
  BatchResult res;
  make_renderer(test::options("embree"))->render(request, res);
  ASSERT_EQ(res.groups, static_cast<int>(batch_->body.parts.size()));
  const Camera& cam = batch_->cameras[0];
  std::vector<std::uint32_t> counts(batch_->body.parts.size(), 0);
  for (int p = 0; p < cam.width * cam.height; ++p)
    if (res.labels[p] != 0) ++counts[static_cast<std::size_t>(label_part(res.labels[p]))];
  for (std::size_t p = 0; p < counts.size(); ++p) EXPECT_EQ(res.group_pixels[p], counts[p]);
  for (float bc : res.bhattacharyya) EXPECT_EQ(bc, 0.0f);  // no reference
}

}  // namespace
}  // namespace hypotrack
