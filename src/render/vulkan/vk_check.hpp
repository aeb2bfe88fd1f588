#pragma once
// VK_CHECK: every Vulkan call that returns a VkResult goes through it, so a failure becomes a
// hypotrack::Error naming the result, the expression and the place (file:line).
#include <vulkan/vulkan.h>

#include <string_view>

#include "hypotrack/render/device_faults.hpp"

namespace hypotrack::vk {

// A device failure (FallbackRenderer recovers from it) carrying the VkResult, so that the
// backend can tell running out of device memory (smaller chunks) from other failures.
class VulkanError : public DeviceError {
public:
  VulkanError(VkResult result, const std::string& message)
      : DeviceError(message, result == VK_ERROR_DEVICE_LOST), result_(result) {}
  VkResult result() const { return result_; }

private:
  VkResult result_;
};

std::string_view result_name(VkResult result);

// A zeroed Vulkan info structure with its sType set.
template <typename T>
T make_info(VkStructureType type) {
  T info{};
  info.sType = type;
  return info;
}

// Throws VulkanError("<file>:<line>: <expression> failed: VK_ERROR_..."); `result` must be < 0.
[[noreturn]] void throw_vk_error(VkResult result, const char* expression, const char* file, int line);

}  // namespace hypotrack::vk

#define VK_CHECK(expr)                                                                     \
  do {                                                                                     \
    const VkResult vk_check_result_ = (expr);                                              \
    if (vk_check_result_ < 0) ::hypotrack::vk::throw_vk_error(vk_check_result_, #expr, __FILE__, __LINE__); \
  } while (false)
