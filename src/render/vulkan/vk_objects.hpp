#pragma once
// Move-only RAII owners, one per Vulkan object family (VMA / Filament style): the destructor
// destroys the handle with the device that created it, so no error path leaks an object.
#include <vulkan/vulkan.h>

#include <utility>

namespace hypotrack::vk {

// An object created from a VkDevice and destroyed by `Destroy(device, handle, nullptr)`.
template <typename Handle, void (*Destroy)(VkDevice, Handle, const VkAllocationCallbacks*)>
class DeviceObject {
public:
  DeviceObject() = default;
  DeviceObject(VkDevice device, Handle handle) : device_(device), handle_(handle) {}
  DeviceObject(DeviceObject&& other) noexcept
      : device_(std::exchange(other.device_, VK_NULL_HANDLE)), handle_(std::exchange(other.handle_, VK_NULL_HANDLE)) {}
  DeviceObject& operator=(DeviceObject&& other) noexcept {
    if (this != &other) {
      reset();
      device_ = std::exchange(other.device_, VK_NULL_HANDLE);
      handle_ = std::exchange(other.handle_, VK_NULL_HANDLE);
    }
    return *this;
  }
  DeviceObject(const DeviceObject&) = delete;
  DeviceObject& operator=(const DeviceObject&) = delete;
  ~DeviceObject() { reset(); }

  Handle get() const { return handle_; }
  explicit operator bool() const { return handle_ != VK_NULL_HANDLE; }
  void reset() {
    if (handle_ != VK_NULL_HANDLE) Destroy(device_, handle_, nullptr);
    handle_ = VK_NULL_HANDLE;
  }

private:
  VkDevice device_ = VK_NULL_HANDLE;
  Handle handle_ = VK_NULL_HANDLE;
};

using BufferObject = DeviceObject<VkBuffer, vkDestroyBuffer>;
using MemoryObject = DeviceObject<VkDeviceMemory, vkFreeMemory>;   // freeing also unmaps
using FenceObject = DeviceObject<VkFence, vkDestroyFence>;
using CommandPoolObject = DeviceObject<VkCommandPool, vkDestroyCommandPool>;
using DescriptorPoolObject = DeviceObject<VkDescriptorPool, vkDestroyDescriptorPool>;
using DescriptorSetLayoutObject = DeviceObject<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using PipelineLayoutObject = DeviceObject<VkPipelineLayout, vkDestroyPipelineLayout>;
using PipelineObject = DeviceObject<VkPipeline, vkDestroyPipeline>;
using ShaderModuleObject = DeviceObject<VkShaderModule, vkDestroyShaderModule>;
using QueryPoolObject = DeviceObject<VkQueryPool, vkDestroyQueryPool>;

// The instance and the logical device own everything else, so they get their own owners.
class InstanceObject {
public:
  InstanceObject() = default;
  explicit InstanceObject(VkInstance instance) : instance_(instance) {}
  InstanceObject(InstanceObject&& o) noexcept : instance_(std::exchange(o.instance_, VK_NULL_HANDLE)) {}
  InstanceObject& operator=(InstanceObject&& o) noexcept {
    if (this != &o) {
      reset();
      instance_ = std::exchange(o.instance_, VK_NULL_HANDLE);
    }
    return *this;
  }
  InstanceObject(const InstanceObject&) = delete;
  InstanceObject& operator=(const InstanceObject&) = delete;
  ~InstanceObject() { reset(); }
  VkInstance get() const { return instance_; }
  void reset() {
    if (instance_ != VK_NULL_HANDLE) vkDestroyInstance(instance_, nullptr);
    instance_ = VK_NULL_HANDLE;
  }

private:
  VkInstance instance_ = VK_NULL_HANDLE;
};

class DeviceHandleObject {
public:
  DeviceHandleObject() = default;
  explicit DeviceHandleObject(VkDevice device) : device_(device) {}
  DeviceHandleObject(DeviceHandleObject&& o) noexcept : device_(std::exchange(o.device_, VK_NULL_HANDLE)) {}
  DeviceHandleObject& operator=(DeviceHandleObject&& o) noexcept {
    if (this != &o) {
      reset();
      device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    }
    return *this;
  }
  DeviceHandleObject(const DeviceHandleObject&) = delete;
  DeviceHandleObject& operator=(const DeviceHandleObject&) = delete;
  ~DeviceHandleObject() { reset(); }
  VkDevice get() const { return device_; }
  void reset() {
    if (device_ != VK_NULL_HANDLE) {
      vkDeviceWaitIdle(device_);  // nothing may still run on objects about to go
      vkDestroyDevice(device_, nullptr);
    }
    device_ = VK_NULL_HANDLE;
  }

private:
  VkDevice device_ = VK_NULL_HANDLE;
};

// The debug messenger is an extension object: its destroy function is looked up at run time.
class DebugMessengerObject {
public:
  DebugMessengerObject() = default;
  DebugMessengerObject(VkInstance instance, VkDebugUtilsMessengerEXT messenger, PFN_vkDestroyDebugUtilsMessengerEXT destroy)
      : instance_(instance), messenger_(messenger), destroy_(destroy) {}
  DebugMessengerObject(DebugMessengerObject&& o) noexcept
      : instance_(std::exchange(o.instance_, VK_NULL_HANDLE)),
        messenger_(std::exchange(o.messenger_, VK_NULL_HANDLE)),
        destroy_(std::exchange(o.destroy_, nullptr)) {}
  DebugMessengerObject& operator=(DebugMessengerObject&& o) noexcept {
    if (this != &o) {
      reset();
      instance_ = std::exchange(o.instance_, VK_NULL_HANDLE);
      messenger_ = std::exchange(o.messenger_, VK_NULL_HANDLE);
      destroy_ = std::exchange(o.destroy_, nullptr);
    }
    return *this;
  }
  DebugMessengerObject(const DebugMessengerObject&) = delete;
  DebugMessengerObject& operator=(const DebugMessengerObject&) = delete;
  ~DebugMessengerObject() { reset(); }
  void reset() {
    if (messenger_ != VK_NULL_HANDLE && destroy_ != nullptr) destroy_(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }

private:
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  PFN_vkDestroyDebugUtilsMessengerEXT destroy_ = nullptr;
};

}  // namespace hypotrack::vk
