#pragma once
// Two renders of one request must agree in every output, bit for bit.
#include <gtest/gtest.h>

#include "hypotrack/render/renderer.hpp"

namespace hypotrack::test {

inline void expect_same_results(const BatchResult& a, const BatchResult& b) {
  EXPECT_EQ(a.rois, b.rois);
  EXPECT_EQ(a.silhouettes, b.silhouettes);
  EXPECT_EQ(a.group_pixels, b.group_pixels);
  EXPECT_EQ(a.bhattacharyya, b.bhattacharyya);
  EXPECT_EQ(a.histograms, b.histograms);
  EXPECT_EQ(a.image_offsets, b.image_offsets);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.depth, b.depth);
}

// `result` is what the Embree renderer gives for `request`, bit for bit (a fallback's check).
inline void expect_embree_results(const BatchRequest& request, const BatchResult& result) {
  RendererOptions embree;
  embree.backend = "embree";
  BatchResult ref;
  make_renderer(embree)->render(request, ref);
  expect_same_results(ref, result);
}

}  // namespace hypotrack::test
