// The one place that maps a backend name to a renderer.
#include <fmt/format.h>

#include "hypotrack/render/renderer.hpp"
#include "hypotrack/util/error.hpp"
#include "render/embree/embree_renderer.hpp"
#include "render/naive_renderer.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack {

std::unique_ptr<Renderer> make_renderer(const RendererOptions& options) {
  if (options.backend == "embree") return make_embree_renderer(options);
  if (options.backend == "naive") return make_naive_renderer(options);
  // The Vulkan renderer itself falls back to Embree when no device works ("auto" semantics).
  if (options.backend == "vulkan" || options.backend == "auto") return make_vulkan_renderer(options);
  throw Error(fmt::format("unknown renderer backend '{}' (expected auto, vulkan, embree or naive)", options.backend));
}

}  // namespace hypotrack
