// hypotrack info: the Vulkan devices (which one is chosen and why each other is not), the
// Embree version, the build options and what renderer 'auto' uses, and why.
#include <embree3/rtcore_config.h>
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/render/auto_backend.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack::cli {
namespace {

nlohmann::json build_options() {
  nlohmann::json j{{"version", HYPOTRACK_VERSION}, {"compiler", __VERSION__}, {"cplusplus", __cplusplus}};
#ifdef NDEBUG
  j["assertions"] = false;
#else
  j["assertions"] = true;
#endif
#ifdef __OPTIMIZE__
  j["optimized"] = true;
#else
  j["optimized"] = false;
#endif
#if defined(__SANITIZE_ADDRESS__)
  j["sanitizers"] = "address,undefined";
#elif defined(__SANITIZE_THREAD__)
  j["sanitizers"] = "thread";
#else
  j["sanitizers"] = "none";
#endif
  j["shaders"] = "SPIR-V embedded at build time (glslang, Vulkan 1.2)";
  return j;
}

nlohmann::json to_json(const AutoChoice& c) {
  nlohmann::json j{{"backend", c.backend}, {"device", c.device}, {"device_type", c.device_type}, {"reason", c.reason},
                   {"cache", c.cache.string()}};
  if (c.calibration)
    j["calibration"] = {{"vulkan_hyp_per_s", c.calibration->vulkan_hyp_per_s},
                        {"embree_hyp_per_s", c.calibration->embree_hyp_per_s},
                        {"measured_at", c.calibration->measured_at},
                        {"key", c.calibration->key}};
  return j;
}

const CommandRegistrar info_registrar(10, [](CLI::App& app) {
  auto device = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto calibrate = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("info", "Vulkan devices, Embree version, build options and what renderer 'auto' uses");
  cmd->add_option("--device", *device, "Vulkan device preference: name substring or index");
  cmd->add_flag("--calibrate", *calibrate,
                "time Vulkan and Embree on this machine (a few seconds) and cache the result for renderer 'auto'");
  cmd->add_flag("--json", *json, "print one JSON object");
  cmd->callback([device, json, calibrate] {
    const VulkanSurvey survey = survey_vulkan_devices(*device);
    nlohmann::json devices = nlohmann::json::array();
    std::string text = fmt::format("hypotrack {}\nVulkan devices:\n", HYPOTRACK_VERSION);
    std::string chosen;
    for (const VulkanDeviceInfo& d : survey.devices) {
      devices.push_back({{"index", d.index}, {"name", d.name}, {"type", d.type}, {"api_version", d.api_version},
                         {"driver", d.driver}, {"chosen", d.chosen}, {"reason", d.reason},
                         {"max_storage_buffer_range", d.max_storage_buffer_range},
                         {"max_compute_shared_memory", d.max_shared_memory},
                         {"max_workgroup_count_x", d.max_workgroup_count}});
      text += fmt::format("  [{}] {} ({}, Vulkan {}, {}){}\n      {}\n", d.index, d.name, d.type, d.api_version,
                          d.driver, d.chosen ? " *" : "", d.reason);
      if (d.chosen) chosen = d.name;
    }
    if (!survey.available) text += fmt::format("  none: {}\n", survey.error);
    else if (survey.devices.empty()) text += "  none: the Vulkan loader found no device\n";
    if (*calibrate) std::cerr << "info: calibrating renderer 'auto' (Vulkan and Embree at 160x120) ...\n";
    const AutoChoice choice = *calibrate ? calibrate_auto_backend(*device) : choose_auto_backend(*device);
    text += fmt::format("renderer 'auto' uses: {} ({})\nEmbree {}\n", choice.backend, choice.reason, RTC_VERSION_STRING);
    const nlohmann::json options = build_options();
    text += fmt::format("build: {}\n", options.dump());
    nlohmann::json out{{"version", HYPOTRACK_VERSION},
                       {"vulkan", {{"available", survey.available}, {"error", survey.error}, {"devices", devices},
                                   {"chosen", chosen}}},
                       {"auto_backend", choice.backend},
                       {"auto", to_json(choice)},
                       {"embree", {{"version", RTC_VERSION_STRING}}},
                       {"build", options}};
    emit(*json, out, text);
  });
});

}  // namespace
}  // namespace hypotrack::cli
