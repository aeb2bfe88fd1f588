// Renderer "auto": a CPU-only Vulkan device gives Embree until a calibration says otherwise;
// the calibration is cached per machine and build in the user's cache folder; a named device
// that does not exist is an error.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "hypotrack/render/auto_backend.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/util/error.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack {
namespace {

// XDG_CACHE_HOME pointed at a fresh folder for one test.
class AutoBackend : public testing::Test {
protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("hypotrack_auto_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    const char* old = std::getenv("XDG_CACHE_HOME");
    if (old != nullptr) old_ = old;
    setenv("XDG_CACHE_HOME", dir_.c_str(), 1);
  }
  void TearDown() override {
    if (old_.empty()) unsetenv("XDG_CACHE_HOME");
    else setenv("XDG_CACHE_HOME", old_.c_str(), 1);
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
  std::string old_;
};

const VulkanDeviceInfo* chosen_device() {
  static const VulkanSurvey survey = survey_vulkan_devices("");
  for (const auto& d : survey.devices)
    if (d.chosen) return &d;
  return nullptr;
}

TEST_F(AutoBackend, CpuVulkanIsEmbreeUntilCalibratedFaster) {
  const VulkanDeviceInfo* device = chosen_device();
  if (device == nullptr) {
    EXPECT_EQ(choose_auto_backend("").backend, "embree");
    GTEST_SKIP() << "no Vulkan device";
  }
  if (device->type != "cpu") {
    const AutoChoice gpu = choose_auto_backend("");
    EXPECT_EQ(gpu.backend, "vulkan") << gpu.reason;
    GTEST_SKIP() << "a GPU: no calibration involved";
  }
  const AutoChoice before = choose_auto_backend("");
  EXPECT_EQ(before.backend, "embree");
  EXPECT_FALSE(before.calibration.has_value());
  EXPECT_NE(before.reason.find("--calibrate"), std::string::npos) << before.reason;
  EXPECT_EQ(before.cache.parent_path(), dir_ / "hypotrack");
  EXPECT_EQ(make_renderer(RendererOptions{})->backend(), "embree");

  const AutoChoice calibrated = calibrate_auto_backend("");
  ASSERT_TRUE(calibrated.calibration.has_value());
  EXPECT_TRUE(std::filesystem::exists(calibrated.cache));
  const AutoCalibration& c = *calibrated.calibration;
  EXPECT_GT(c.vulkan_hyp_per_s, 0.0);
  EXPECT_GT(c.embree_hyp_per_s, 0.0);
  EXPECT_EQ(calibrated.backend, c.vulkan_hyp_per_s > c.embree_hyp_per_s ? "vulkan" : "embree");
  EXPECT_NE(calibrated.reason.find("hyp/s"), std::string::npos) << calibrated.reason;

  // A later process reads the cache and makes the same choice.
  const AutoChoice cached = choose_auto_backend("");
  ASSERT_TRUE(cached.calibration.has_value());
  EXPECT_EQ(cached.backend, calibrated.backend);
  EXPECT_EQ(cached.calibration->vulkan_hyp_per_s, c.vulkan_hyp_per_s);
  EXPECT_EQ(make_renderer(RendererOptions{})->backend(), calibrated.backend);
}

TEST_F(AutoBackend, NamedDeviceThatDoesNotExistIsAnError) {
  EXPECT_THROW(choose_auto_backend("no-such-device"), Error);
  for (const char* backend : {"auto", "vulkan"}) {
    RendererOptions o;
    o.backend = backend;
    o.device = "no-such-device";
    try {
      make_renderer(o);
      FAIL() << backend << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("no-such-device"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace hypotrack
