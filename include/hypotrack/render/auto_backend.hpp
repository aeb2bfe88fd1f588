#pragma once
// What renderer "auto" means on this machine. A real GPU (discrete, integrated, virtual) runs
// Vulkan. A CPU-only Vulkan implementation (lavapipe, SwiftShader) competes with Embree for
// the same cores and is usually slower: Embree, unless a calibration (both backends on the
// benchmark's 160×120 workload, batch 256, scores only), cached per machine and build in the
// user's cache folder, measured Vulkan faster. Without a device, Embree.
#include <filesystem>
#include <optional>
#include <string>

namespace hypotrack {

struct AutoCalibration {
  double vulkan_hyp_per_s = 0.0;
  double embree_hyp_per_s = 0.0;
  std::string key;           // machine and build it was measured on
  std::string measured_at;   // UTC, ISO 8601
};

struct AutoChoice {
  std::string backend;       // "vulkan" or "embree"
  std::string device;        // the Vulkan device considered (empty: none)
  std::string device_type;   // its type: "discrete", "integrated", "virtual", "cpu"
  std::string reason;        // one line, with the figures when a calibration decided
  std::optional<AutoCalibration> calibration;
  std::filesystem::path cache;   // where the calibration is (or would be) cached
};

// The choice for a device preference (name substring or index; empty = best), reading the
// cache only. Throws Error when a preference is given and no such device exists.
AutoChoice choose_auto_backend(const std::string& device);

// Measures both backends (a few seconds on two cores), writes the cache atomically and returns
// the new choice.
AutoChoice calibrate_auto_backend(const std::string& device);

// Throws Error when `device` (non-empty) names no usable Vulkan device: a named device is
// never silently replaced.
void require_vulkan_device(const std::string& device);

// $XDG_CACHE_HOME/hypotrack, else ~/.cache/hypotrack.
std::filesystem::path user_cache_dir();

}  // namespace hypotrack
