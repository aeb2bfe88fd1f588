#pragma once
// One view's observation of the current frame, as the observe layer produces it
// (ViewObserver::view) and the renderer reduces against it (BatchRequest::observations).
#include <cstdint>
#include <span>

namespace hypotrack {

// Images are row-major, width × height, spans into their producer's buffers.
struct ViewObservation {
  int width = 0;
  int height = 0;
  std::span<const std::uint16_t> bins;          // colour bin 0..1151 per pixel (observe/colour_bins)
  std::span<const std::uint8_t> foreground;     // foreground probability × 255 per pixel
  std::span<const std::uint8_t> edge_distance;  // optional (empty): distance to the nearest edge, pixels, saturated at 255
};

}  // namespace hypotrack
