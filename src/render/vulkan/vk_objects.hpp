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
using BufferViewObject = DeviceObject<VkBufferView, vkDestroyBufferView>;
using MemoryObject = DeviceObject<VkDeviceMemory, vkFreeMemory>;   // freeing also unmaps
using FenceObject = DeviceObject<VkFence, vkDestroyFence>;
using CommandPoolObject = DeviceObject<VkCommandPool, vkDestroyCommandPool>;
using DescriptorPoolObject = DeviceObject<VkDescriptorPool, vkDestroyDescriptorPool>;
using DescriptorSetLayoutObject = DeviceObject<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using PipelineLayoutObject = DeviceObject<VkPipelineLayout, vkDestroyPipelineLayout>;
using PipelineObject = DeviceObject<VkPipeline, vkDestroyPipeline>;
using ShaderModuleObject = DeviceObject<VkShaderModule, vkDestroyShaderModule>;
using QueryPoolObject = DeviceObject<VkQueryPool, vkDestroyQueryPool>;

// The instance and the logical device own everything else: their owners destroy them alone.
template <typename Handle, void (*Destroy)(Handle)>
class RootObject {
public:
  RootObject() = default;
  explicit RootObject(Handle handle) : handle_(handle) {}
  RootObject(RootObject&& o) noexcept : handle_(std::exchange(o.handle_, VK_NULL_HANDLE)) {}
  RootObject& operator=(RootObject&& o) noexcept {
    if (this != &o) {
      reset();
      handle_ = std::exchange(o.handle_, VK_NULL_HANDLE);
    }
    return *this;
  }
  RootObject(const RootObject&) = delete;
  RootObject& operator=(const RootObject&) = delete;
  ~RootObject() { reset(); }
  Handle get() const { return handle_; }
  void reset() {
    if (handle_ != VK_NULL_HANDLE) Destroy(handle_);
    handle_ = VK_NULL_HANDLE;
  }

private:
  Handle handle_ = VK_NULL_HANDLE;
};

inline void destroy_instance(VkInstance instance) { vkDestroyInstance(instance, nullptr); }
inline void destroy_device(VkDevice device) {
  vkDeviceWaitIdle(device);  // nothing may still run on objects about to go
  vkDestroyDevice(device, nullptr);
}
using InstanceObject = RootObject<VkInstance, destroy_instance>;
using DeviceHandleObject = RootObject<VkDevice, destroy_device>;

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
