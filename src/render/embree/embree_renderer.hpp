#pragma once
// The Embree 3 CPU reference backend ("embree"): analytic primitives as Embree user geometry with
// exact intersection (render/primitive_intersect.hpp), parallel over (hypothesis, view) with TBB.
#include <memory>

#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

std::unique_ptr<Renderer> make_embree_renderer(const RendererOptions& options);

}  // namespace hypotrack
