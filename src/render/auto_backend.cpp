// Renderer "auto": which backend, and why (include/hypotrack/render/auto_backend.hpp).
#include "hypotrack/render/auto_backend.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <thread>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/throughput.hpp"
#include "hypotrack/render/workload.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "render/vulkan/vulkan_renderer.hpp"
#include "shaders/render.spv.h"

namespace hypotrack {
namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown cpu";
}

// FNV-1a over the machine (CPU, cores, Vulkan device and driver) and the build (version and
// the kernel's SPIR-V): a new build or another machine calibrates afresh.
std::string calibration_key(const VulkanDeviceInfo& device) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<const unsigned char*>(data)[i]) * 1099511628211ull;
  };
  const std::string text = fmt::format("{}|{}|{}|{}|{}", cpu_model(), std::thread::hardware_concurrency(), device.name,
                                       device.driver, HYPOTRACK_VERSION);
  mix(text.data(), text.size());
  mix(shaders::render_spv, sizeof(shaders::render_spv));
  return fmt::format("{:016x}", h);
}

struct Considered {
  VulkanDeviceInfo device;
  bool found = false;
};

Considered chosen_device(const std::string& preference) {
  const VulkanSurvey survey = survey_vulkan_devices(preference);
  for (const VulkanDeviceInfo& d : survey.devices)
    if (d.chosen) return {d, true};
  if (!preference.empty())
    throw Error(fmt::format("Vulkan device '{}' does not exist or is unusable ({}); `hypotrack info` lists the devices",
                            preference, survey.available ? "no device matches" : survey.error));
  return {};
}

std::optional<AutoCalibration> read_calibration(const std::filesystem::path& path, const std::string& key) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    AutoCalibration c{j.at("vulkan_hyp_per_s").get<double>(), j.at("embree_hyp_per_s").get<double>(),
                      j.at("key").get<std::string>(), j.at("measured_at").get<std::string>()};
    if (c.key == key) return c;
  } catch (const nlohmann::json::exception&) {
    std::cerr << "hypotrack: ignoring the unreadable calibration cache " << path.string() << "\n";
  }
  return std::nullopt;
}

AutoChoice decide(const Considered& considered) {
  AutoChoice choice;
  if (!considered.found) {
    choice.backend = "embree";
    choice.reason = "no usable Vulkan device";
    return choice;
  }
  const VulkanDeviceInfo& d = considered.device;
  choice.device = d.name;
  choice.device_type = d.type;
  if (d.type != "cpu") {
    choice.backend = "vulkan";
    choice.reason = fmt::format("{} is a {} GPU", d.name, d.type);
    return choice;
  }
  const std::string key = calibration_key(d);
  choice.cache = user_cache_dir() / fmt::format("auto-backend-{}.json", key);
  choice.calibration = read_calibration(choice.cache, key);
  if (!choice.calibration) {
    choice.backend = "embree";
    choice.reason = fmt::format("{} runs on the CPU, where Embree is usually faster; no calibration for this machine "
                                "and build (`hypotrack info --calibrate` measures both)",
                                d.name);
    return choice;
  }
  const AutoCalibration& c = *choice.calibration;
  choice.backend = c.vulkan_hyp_per_s > c.embree_hyp_per_s ? "vulkan" : "embree";
  choice.reason = fmt::format("{} runs on the CPU; calibration at 160x120 (batch 256, scores only, {}): Vulkan {:.0f} "
                              "hyp/s, Embree {:.0f} hyp/s",
                              d.name, c.measured_at, c.vulkan_hyp_per_s, c.embree_hyp_per_s);
  return choice;
}

}  // namespace

std::filesystem::path user_cache_dir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0')
    return std::filesystem::path(xdg) / "hypotrack";
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0')
    return std::filesystem::path(home) / ".cache" / "hypotrack";
  throw Error("neither XDG_CACHE_HOME nor HOME is set: no user cache folder for the calibration");
}

AutoChoice choose_auto_backend(const std::string& device) { return decide(chosen_device(device)); }

void require_vulkan_device(const std::string& device) {
  if (!device.empty()) chosen_device(device);
}

AutoChoice calibrate_auto_backend(const std::string& device) {
  const Considered considered = chosen_device(device);
  if (!considered.found || considered.device.type != "cpu") return decide(considered);   // nothing to measure

  const BvhFile bvh = read_bvh(default_motion_path());
  const BodyModel body = build_body_model(bvh.skeleton);
  RendererOptions embree_options;
  embree_options.backend = "embree";
  auto embree = make_renderer(embree_options);
  RendererOptions vulkan_options;
  vulkan_options.backend = "vulkan";
  vulkan_options.device = device;
  auto vulkan = make_renderer(vulkan_options);
  if (vulkan->backend() != "vulkan") throw Error("calibration: the Vulkan renderer fell back to Embree");
  WorkloadOptions wopt;
  wopt.hypotheses = 256;
  Workload workload(bvh, body, wopt, *embree);
  ThroughputOptions topt;
  topt.hypotheses = 256;
  topt.repeat = 3;
  AutoCalibration c;
  c.vulkan_hyp_per_s = measure_throughput(*vulkan, workload, topt).hyp_per_s;
  c.embree_hyp_per_s = measure_throughput(*embree, workload, topt).hyp_per_s;
  c.key = calibration_key(considered.device);
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  c.measured_at = stamp;

  const std::filesystem::path dir = user_cache_dir();
  create_output_folder(dir);
  const nlohmann::json j = {{"vulkan_hyp_per_s", c.vulkan_hyp_per_s}, {"embree_hyp_per_s", c.embree_hyp_per_s},
                            {"key", c.key}, {"measured_at", c.measured_at}, {"device", considered.device.name}};
  write_file_atomic(dir / fmt::format("auto-backend-{}.json", c.key), [&](std::ostream& o) { o << j.dump(2) << '\n'; });
  return decide(considered);
}

}  // namespace hypotrack
