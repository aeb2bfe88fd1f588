#pragma once
// The Vulkan compute backend (docs/vulkan.md). make_vulkan_renderer returns a FallbackRenderer
// (fallback_renderer.hpp) that runs on the selected Vulkan device and falls back to Embree —
// saying so once on stderr — when no device works, device creation fails, a render fails with a
// Vulkan error, or the device is lost twice (it is recreated once). Results name the backend
// that produced them. Tests simulate those failures with RendererOptions::faults.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

struct VulkanOptions {
  // Upper bound on the (hypothesis, view) items per dispatch; 0 = derived from device limits
  // only. Tests set it small to exercise chunking.
  std::size_t max_chunk_items = 0;
  // Upper bound on the label scratch, pixels; 0 = derived from device limits (and 16 Mi pixels).
  std::size_t max_chunk_pixels = 0;
  // Upper bound on the per-item list of occupied histogram bins; 0 = what shared memory allows,
  // at most 1024. Tests set it to 1 to exercise the fallbacks for items with more bins.
  std::size_t max_bin_list = 0;
  // The smallest invocations per workgroup, a power of two from 8 to 1024; 0 = the device's
  // (64 on a GPU, one subgroup on a CPU device). Tests run a GPU's 64 on lavapipe.
  std::uint32_t min_workgroup = 0;
  // Where the reductions (silhouettes, histograms, Bhattacharyya) run. Automatic: in the kernel
  // on a GPU; on a CPU device (lavapipe) the kernel only renders and the host reduces the mapped
  // (label, depth) scratch with the CPU backends' code, since lavapipe turns the kernel's
  // per-pixel atomics into scalar loops (docs/vulkan.md; 0.60-0.68x the CPU time at 160x120). The
  // environment variable HYPOTRACK_VULKAN_REDUCE=kernel|host overrides Automatic (verify,
  // bench, scripts/gpu-check.sh); tests run both on lavapipe.
  enum class Reductions { Automatic, Kernel, Host };
  Reductions reductions = Reductions::Automatic;
};

std::unique_ptr<Renderer> make_vulkan_renderer(const RendererOptions& options);
std::unique_ptr<Renderer> make_vulkan_renderer(const RendererOptions& options, const VulkanOptions& vulkan);

// The kernel configuration of a renderer's last Vulkan dispatch against the device's limits
// (bench, scripts/gpu-check.sh): invocations per workgroup, shared memory, and the driver's own
// statistics of the pipeline (registers and the like) where it reports them
// (VK_KHR_pipeline_executable_properties; lavapipe does not).
struct VulkanKernelInfo {
  std::uint32_t workgroup_size = 0, workgroup_limit = 0;
  std::size_t shared_bytes = 0, shared_limit = 0;
  bool host_reductions = false;   // the kernel only rendered; the host reduced (VulkanOptions::reductions)
  std::vector<std::pair<std::string, std::string>> statistics;   // name, value as the driver reports them
};
std::optional<VulkanKernelInfo> vulkan_kernel_info(const Renderer& renderer);

// What `hypotrack info` shows about one Vulkan device.
struct VulkanDeviceInfo {
  int index = 0;
  std::string name, type, api_version, driver;
  bool chosen = false;
  std::string reason;
  std::size_t max_storage_buffer_range = 0;
  std::size_t max_shared_memory = 0;
  std::size_t max_workgroup_count = 0;
};
struct VulkanSurvey {
  bool available = false;   // an instance could be created
  std::string error;        // why not
  std::vector<VulkanDeviceInfo> devices;
};
VulkanSurvey survey_vulkan_devices(const std::string& preference);

}  // namespace hypotrack
