#pragma once
// The Vulkan instance, device selection (vk-bootstrap style: every device is listed with the
// reason it was or was not chosen; a CPU device such as lavapipe is accepted), the logical
// device with one compute queue, buffers and fenced submissions.
#include <vulkan/vulkan.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/render/device_faults.hpp"
#include "render/vulkan/vk_objects.hpp"

namespace hypotrack::vk {

struct ContextOptions {
  std::string device;       // name substring (case-insensitive) or index; empty = best by type
  bool validation = false;  // Khronos validation layer + a messenger that records every message
  DeviceFaults faults;      // to simulate (tests): creation refused, lost submissions
};

// One physical device as seen by selection.
struct DeviceReport {
  int index = 0;
  std::string name;
  std::string type;         // "discrete", "integrated", "virtual", "cpu", "other"
  std::string api_version;  // "1.3.230"
  std::string driver;       // driver name and info when the driver reports them
  bool suitable = false;    // meets the requirements (Vulkan 1.2, a compute queue)
  bool chosen = false;
  std::string reason;       // why chosen, or why rejected
  VkDeviceSize max_storage_buffer_range = 0;
  std::uint32_t max_shared_memory = 0;
  std::uint32_t max_workgroup_count_x = 0;
};

// Validation layer messages, recorded by the debug messenger (tests fail on any).
class MessageLog {
public:
  void add(std::string message);
  std::vector<std::string> messages() const;

private:
  mutable std::mutex mutex_;
  std::vector<std::string> messages_;
};

// Creates an instance and rates every physical device; no logical device is created. Throws
// VulkanError when no instance can be created (no loader or driver).
std::vector<DeviceReport> survey_devices(const ContextOptions& options);

// A buffer bound to its own allocation; host-visible buffers stay mapped for their lifetime.
struct Buffer {
  BufferObject buffer;
  MemoryObject memory;
  VkDeviceSize size = 0;
  void* mapped = nullptr;   // null unless host-visible
  template <typename T>
  T* data() const { return static_cast<T*>(mapped); }
};

enum class MemoryUse {
  Device,     // written and read by kernels only (labels, histogram scratch); mapped when the device allows it
  Upload,     // written by the host every call
  Readback,   // written by kernels, read by the host
};

class Context;

// One command buffer in flight. It holds shared ownership of every buffer it uses, so nothing
// it touches is freed before its fence signals; the destructor waits for the fence.
class Submission {
public:
  Submission(const Context& context, VkCommandBuffer commands, FenceObject fence,
             std::vector<std::shared_ptr<const Buffer>> keep_alive);
  Submission(Submission&&) noexcept = default;
  Submission& operator=(Submission&&) = delete;
  Submission(const Submission&) = delete;
  ~Submission();
  void wait();   // throws VulkanError (VK_ERROR_DEVICE_LOST, ...)

private:
  const Context* context_;
  VkCommandBuffer commands_;
  FenceObject fence_;
  std::vector<std::shared_ptr<const Buffer>> keep_alive_;
  bool done_ = false;
};

class Context {
public:
  explicit Context(const ContextOptions& options);
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  ~Context();

  VkDevice device() const { return device_.get(); }
  VkPhysicalDevice physical_device() const { return physical_; }
  const VkPhysicalDeviceLimits& limits() const { return properties_.limits; }
  VkPhysicalDeviceType type() const { return properties_.deviceType; }
  std::uint32_t subgroup_size() const { return subgroup_size_; }   // invocations a SIMD device runs at once
  const DeviceReport& report() const { return report_; }
  std::string device_name() const { return report_.name; }
  const MessageLog& messages() const { return *log_; }
  // VK_KHR_pipeline_executable_properties is enabled: pipelines can report their statistics.
  bool pipeline_statistics() const { return pipeline_statistics_; }
  // The largest memory heap: a request's buffers must stay within a share of it (lavapipe
  // reports no out-of-memory, so allocation failure is never relied on).
  VkDeviceSize largest_heap() const {
    VkDeviceSize largest = 0;
    for (std::uint32_t i = 0; i < memory_.memoryHeapCount; ++i) largest = std::max(largest, memory_.memoryHeaps[i].size);
    return largest;
  }

  std::shared_ptr<Buffer> create_buffer(VkDeviceSize size, MemoryUse use) const;
  ShaderModuleObject create_shader(std::span<const std::uint32_t> spirv) const;

  // The injected fault DeviceFaults::lost_after_submissions = N: every submission after the
  // first N reports VK_ERROR_DEVICE_LOST, as a device lost for good would. True when this wait
  // is one of those.
  bool inject_device_loss() const { return lose_after_ && waits_.fetch_add(1) >= *lose_after_; }

  // Records into a fresh command buffer and submits it.
  template <typename Record>
  Submission submit(std::vector<std::shared_ptr<const Buffer>> keep_alive, Record&& record) const {
    VkCommandBuffer commands = begin_commands();
    record(commands);
    return end_and_submit(commands, std::move(keep_alive));
  }

private:
  friend class Submission;
  VkCommandBuffer begin_commands() const;
  Submission end_and_submit(VkCommandBuffer commands, std::vector<std::shared_ptr<const Buffer>> keep_alive) const;
  void free_commands(VkCommandBuffer commands) const;
  std::uint32_t memory_type(std::uint32_t type_bits, MemoryUse use) const;

  std::unique_ptr<MessageLog> log_;   // stable address for the messenger's user data
  InstanceObject instance_;
  DebugMessengerObject messenger_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_{};
  std::uint32_t subgroup_size_ = 0;
  DeviceReport report_;
  DeviceHandleObject device_;
  VkQueue queue_ = VK_NULL_HANDLE;
  std::uint32_t queue_family_ = 0;
  CommandPoolObject pool_;
  mutable std::mutex pool_mutex_;
  bool pipeline_statistics_ = false;
  std::optional<long> lose_after_;
  mutable std::atomic<long> waits_{0};
};

}  // namespace hypotrack::vk
