#pragma once
// A constructed scene whose cue values are known by hand: one box part, 20 × 40 pixels at
// pixels [22, 42) × [12, 52) of a 64 × 64 orthographic view (100 px/m).
#include <cstdint>
#include <vector>

#include "render/render_fixtures.hpp"

namespace hypotrack::test {

struct BoxScene : HandScene {
  static constexpr int kSize = 64;
  static constexpr int kX0 = 22, kX1 = 42, kY0 = 12, kY1 = 52;
  std::vector<std::uint16_t> bins = std::vector<std::uint16_t>(kSize * kSize, 0);
  std::vector<std::uint8_t> fg = std::vector<std::uint8_t>(kSize * kSize, 0);
  std::vector<std::uint8_t> edges = std::vector<std::uint8_t>(kSize * kSize, 0);

  BoxScene() {
    // Part z along world y, part x along world x: the box's 0.2 × 0.4 m face looks at the camera.
    body.parts.push_back(make_part("torso", PrimitiveKind::Box, 0.1, 0.1, 1.0, 0.4,
                                   frame({0.0, -0.2, 2.0}, {0.0, 1.0, 0.0}, {1.0, 0.0, 0.0})));
    views.push_back(orthographic(kSize, kSize, 100.0));
    views.back().name = "box";
  }
  bool inside(int x, int y) const { return x >= kX0 && x < kX1 && y >= kY0 && y < kY1; }
  ViewObservation observation() const {
    ViewObservation v;
    v.width = v.height = kSize;
    v.bins = bins;
    v.foreground = fg;
    v.edge_distance = edges;
    return v;
  }
};

}  // namespace hypotrack::test
