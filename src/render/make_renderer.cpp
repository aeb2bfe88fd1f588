// The one place that maps a backend name to a renderer.
#include <fmt/format.h>

#include "hypotrack/render/auto_backend.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/util/error.hpp"
#include "render/embree/embree_renderer.hpp"
#include "render/naive_renderer.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack {

std::unique_ptr<Renderer> make_renderer(const RendererOptions& options) {
  if (options.backend == "embree") return make_embree_renderer(options);
  if (options.backend == "naive") return make_naive_renderer(options);
  // A named device must exist; past that, make_vulkan_renderer's FallbackRenderer falls back to
  // Embree when the device fails.
  if (options.backend == "vulkan") {
    require_vulkan_device(options.device);
    return make_vulkan_renderer(options);
  }
  if (options.backend == "auto") {
    if (choose_auto_backend(options.device).backend == "vulkan") return make_vulkan_renderer(options);
    RendererOptions embree = options;
    embree.backend = "embree";
    return make_embree_renderer(embree);
  }
  throw Error(fmt::format("unknown renderer backend '{}' (expected auto, vulkan, embree or naive)", options.backend));
}

}  // namespace hypotrack
