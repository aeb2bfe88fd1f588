// FallbackRenderer (include/hypotrack/render/fallback_renderer.hpp) with scripted renderers, no
// device: when it recreates the primary, when it falls back, what it says, what reaches the
// caller. The Vulkan backend behind it: vulkan_faults_test.cpp, vulkan_renderer_test.cpp.
#include <gtest/gtest.h>

#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hypotrack/render/fallback_renderer.hpp"

namespace hypotrack {
namespace {

enum class Outcome { Rendered, Lost, Failed, BadRequest };

// A renderer whose renders go as the shared script says (Rendered once the script is empty);
// its device is named by the order it was made in, and so is its one validation message.
class ScriptedRenderer final : public Renderer {
public:
  ScriptedRenderer(std::string name, int serial, std::deque<Outcome>& script)
      : name_(std::move(name)), serial_(serial), script_(script) {}
  std::string_view backend() const override { return name_; }
  std::string device() const override { return name_ + " device " + std::to_string(serial_); }
  void render(const BatchRequest&, BatchResult& result) override {
    const Outcome next = script_.empty() ? Outcome::Rendered : script_.front();
    if (!script_.empty()) script_.pop_front();
    switch (next) {
      case Outcome::Lost: throw DeviceError(device() + " lost", true);
      case Outcome::Failed: throw DeviceError(device() + " failed", false);
      case Outcome::BadRequest: throw Error("bad request");
      case Outcome::Rendered: break;
    }
    result.backend = name_;
    result.device = device();
  }
  std::vector<std::string> validation_messages() const override { return {"message of " + device()}; }

private:
  std::string name_;
  int serial_;
  std::deque<Outcome>& script_;
};

// A primary ("gpu") and a fallback ("cpu") with their scripts; the primary's factory throws
// `refuse` as the made-count reaches it (0: never).
struct Scene {
  std::deque<Outcome> gpu_script, cpu_script;
  int gpu_made = 0, cpu_made = 0;
  int refuse = 0;

  std::unique_ptr<FallbackRenderer> make() {
    return std::make_unique<FallbackRenderer>(
        RendererFactory{"GPU", [this]() -> std::unique_ptr<Renderer> {
                          if (++gpu_made == refuse) throw Error("no device today");
                          return std::make_unique<ScriptedRenderer>("gpu", gpu_made, gpu_script);
                        }},
        RendererFactory{"CPU", [this] { return std::make_unique<ScriptedRenderer>("cpu", ++cpu_made, cpu_script); }});
  }
};

// What `run` writes to stderr.
std::string stderr_of(const std::function<void()>& run) {
  testing::internal::CaptureStderr();
  run();
  return testing::internal::GetCapturedStderr();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The scene's renderer, made and asked for `batches` batches, and what that wrote to stderr.
struct Run {
  std::unique_ptr<FallbackRenderer> renderer;
  std::vector<BatchResult> results;
  std::string err;
};
Run run(Scene& scene, int batches) {
  Run r;
  r.results.resize(static_cast<std::size_t>(batches));
  r.err = stderr_of([&] {
    r.renderer = scene.make();
    for (BatchResult& result : r.results) r.renderer->render({}, result);
  });
  return r;
}

const std::string kFellBack = "falling back to the CPU renderer";

TEST(FallbackRenderer, WorkingPrimaryRendersEverything) {
  Scene scene;
  const auto [renderer, results, err] = run(scene, 2);
  const BatchResult &a = results[0], &b = results[1];
  EXPECT_EQ(err, "");
  EXPECT_EQ(renderer->backend(), "gpu");
  EXPECT_EQ(renderer->device(), "gpu device 1");
  EXPECT_EQ(a.device, "gpu device 1");
  EXPECT_EQ(b.device, "gpu device 1");
  EXPECT_NE(renderer->primary(), nullptr);
  EXPECT_EQ(scene.cpu_made, 0);
  EXPECT_EQ(renderer->validation_messages(), std::vector<std::string>{"message of gpu device 1"});
}

TEST(FallbackRenderer, PrimaryThatCannotBeMadeFallsBackOnce) {
  Scene scene;
  scene.refuse = 1;
  const auto [renderer, results, err] = run(scene, 2);
  const BatchResult &a = results[0], &b = results[1];
  EXPECT_EQ(err, "hypotrack: GPU renderer unavailable (no device today); " + kFellBack + "\n");
  EXPECT_EQ(renderer->backend(), "cpu");
  EXPECT_EQ(a.backend, "cpu");
  EXPECT_EQ(b.backend, "cpu");
  EXPECT_EQ(renderer->primary(), nullptr);
  EXPECT_EQ(scene.cpu_made, 1);
  EXPECT_TRUE(renderer->validation_messages().empty());
}

TEST(FallbackRenderer, LostDeviceIsRecreatedAndTheBatchRetried) {
  Scene scene;
  scene.gpu_script = {Outcome::Lost};
  const auto [renderer, results, err] = run(scene, 1);
  const BatchResult& r = results[0];
  EXPECT_EQ(err, "hypotrack: GPU device lost (gpu device 1 lost); recreating it once\n");
  EXPECT_EQ(r.device, "gpu device 2");
  EXPECT_EQ(renderer->backend(), "gpu");
  EXPECT_EQ(scene.cpu_made, 0);
  // The retired device's messages stay.
  EXPECT_EQ(renderer->validation_messages(),
            (std::vector<std::string>{"message of gpu device 1", "message of gpu device 2"}));
}

TEST(FallbackRenderer, SecondLossFallsBackForGood) {
  Scene scene;
  scene.gpu_script = {Outcome::Lost, Outcome::Lost};
  const auto [renderer, results, err] = run(scene, 2);
  const BatchResult &a = results[0], &b = results[1];
  EXPECT_EQ(count(err, "recreating it once"), 1u) << err;
  EXPECT_EQ(count(err, kFellBack), 1u) << err;
  EXPECT_NE(err.find("(after recreating the device: gpu device 2 lost)"), std::string::npos) << err;
  EXPECT_EQ(a.backend, "cpu");
  EXPECT_EQ(b.backend, "cpu");
  EXPECT_EQ(scene.gpu_made, 2);
  EXPECT_EQ(renderer->validation_messages(),
            (std::vector<std::string>{"message of gpu device 1", "message of gpu device 2"}));
}

// Recreated once per renderer: a loss in a later batch, after a recreation that worked, ends the primary.
TEST(FallbackRenderer, LossAfterARecreationThatWorkedFallsBack) {
  Scene scene;
  scene.gpu_script = {Outcome::Lost, Outcome::Rendered, Outcome::Lost};
  const auto [renderer, results, err] = run(scene, 2);
  const BatchResult &a = results[0], &b = results[1];
  EXPECT_EQ(a.device, "gpu device 2");
  EXPECT_EQ(b.backend, "cpu");
  EXPECT_EQ(count(err, "recreating it once"), 1u) << err;
  EXPECT_EQ(count(err, kFellBack), 1u) << err;
}

TEST(FallbackRenderer, RecreationThatFailsFallsBack) {
  Scene scene;
  scene.gpu_script = {Outcome::Lost};
  scene.refuse = 2;
  const auto [renderer, results, err] = run(scene, 1);
  const BatchResult& r = results[0];
  EXPECT_NE(err.find("(after recreating the device: no device today); " + kFellBack), std::string::npos) << err;
  EXPECT_EQ(r.backend, "cpu");
}

TEST(FallbackRenderer, OtherDeviceFailureFallsBackWithoutRecreating) {
  Scene scene;
  scene.gpu_script = {Outcome::Failed};
  const auto [renderer, results, err] = run(scene, 1);
  const BatchResult& r = results[0];
  EXPECT_EQ(err, "hypotrack: GPU renderer unavailable (gpu device 1 failed); " + kFellBack + "\n");
  EXPECT_EQ(r.backend, "cpu");
  EXPECT_EQ(scene.gpu_made, 1);
}

TEST(FallbackRenderer, BadRequestReachesTheCallerAndKeepsThePrimary) {
  Scene scene;
  scene.gpu_script = {Outcome::BadRequest};
  std::unique_ptr<FallbackRenderer> renderer = scene.make();
  BatchResult r;
  EXPECT_THROW(renderer->render({}, r), Error);
  EXPECT_EQ(renderer->backend(), "gpu");
  renderer->render({}, r);
  EXPECT_EQ(r.device, "gpu device 1");
  EXPECT_EQ(scene.cpu_made, 0);
}

}  // namespace
}  // namespace hypotrack
