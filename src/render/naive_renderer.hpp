#pragma once
// The naive reference ("naive"): one thread, every primitive tested at every pixel of the full
// frame. The benchmarks' baseline and a second, independent reference for the tests.
#include <memory>

#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

std::unique_ptr<Renderer> make_naive_renderer(const RendererOptions& options);

}  // namespace hypotrack
