// The naive reference: one thread, every primitive at every pixel of the full frame, the parts
// tried in index order with "strictly nearer replaces" (the rule every backend reproduces).
#include "render/naive_renderer.hpp"

#include <tbb/task_arena.h>

#include <chrono>
#include <limits>

#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/render/primitive_intersect.hpp"
#include "render/cpu_reduction.hpp"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;

class NaiveRenderer final : public Renderer {
public:
  NaiveRenderer() : arena_(1) {}

  std::string_view backend() const override { return "naive"; }
  std::string device() const override { return "1 CPU thread, plain per-pixel loop"; }

  void render(const BatchRequest& request, BatchResult& result) override {
    // One thread throughout, batch preparation included.
    arena_.execute([&] { render_single_thread(request, result); });
  }

private:
  void render_single_thread(const BatchRequest& request, BatchResult& result) {
    const auto t0 = Clock::now();
    prepare_batch(request, prepared_);
    plan_.setup(request, prepared_);
    render_detail::prepare_result(plan_, backend(), device(), result);
    reduction_.reserve(plan_.groups);
    const auto t1 = Clock::now();
    double render_s = 0, reduce_s = 0;
    const int P = prepared_.parts;
    for (int h = 0; h < prepared_.hypotheses; ++h) {
      for (int v = 0; v < prepared_.views; ++v) {
        const auto r0 = Clock::now();
        const ViewParams& view = prepared_.view(v);
        const Roi frame{0, 0, view.width, view.height};
        labels_.resize(frame.area());
        depth_.resize(frame.area());
        std::size_t at = 0;
        for (int y = 0; y < view.height; ++y) {
          for (int x = 0; x < view.width; ++x, ++at) {
            float o[3], d[3];
            pixel_ray(view, x, y, o, d);
            float best = std::numeric_limits<float>::infinity();
            std::uint32_t label = kBackgroundLabel;
            for (int p = 0; p < P; ++p) {
              float po[3], pd[3];
              ray_to_part(prepared_.instance(h, v, p).camera_to_part, o, d, po, pd);
              PrimitiveHit hit;
              if (intersect_primitive(prepared_.primitives[p], po, pd, best, hit)) {
                best = hit.t;
                label = prepared_.primitives[p].label_base + hit.region;
              }
            }
            labels_[at] = label;
            depth_[at] = label == kBackgroundLabel ? 0.0f : best;
          }
        }
        const auto r1 = Clock::now();
        render_detail::reduce_item(plan_, h, v, frame, labels_.data(), depth_.data(), reduction_, result);
        render_s += std::chrono::duration<double>(r1 - r0).count();
        reduce_s += std::chrono::duration<double>(Clock::now() - r1).count();
      }
    }
    result.stages.upload_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    result.stages.render_ms = render_s * 1e3;
    result.stages.reduce_ms = reduce_s * 1e3;
  }

  tbb::task_arena arena_;
  PreparedBatch prepared_;
  render_detail::ReductionPlan plan_;
  render_detail::ReductionScratch reduction_;
  std::vector<std::uint32_t> labels_;
  std::vector<float> depth_;
};

}  // namespace

std::unique_ptr<Renderer> make_naive_renderer(const RendererOptions&) { return std::make_unique<NaiveRenderer>(); }

}  // namespace hypotrack
