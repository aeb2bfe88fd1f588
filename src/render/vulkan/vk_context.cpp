#include "render/vulkan/vk_context.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <iostream>
#include <tuple>

// GCC defines __SANITIZE_ADDRESS__ under -fsanitize=address; clang 14 (the fuzz build) only
// answers __has_feature.
#if defined(__SANITIZE_ADDRESS__)
#define HYPOTRACK_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HYPOTRACK_ASAN 1
#endif
#endif
#if defined(HYPOTRACK_ASAN)
#include <sanitizer/lsan_interface.h>
#endif

#include "render/vulkan/vk_check.hpp"

namespace hypotrack::vk {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

// Lavapipe detects the CPU when it first lists its device and keeps what it allocates there (on
// AMD Zen, the L3 cache masks) in a static of its own; the loader unloads the driver at
// vkDestroyInstance, and LeakSanitizer then reports the block as leaked "in <unknown module>".
// A suppression cannot name it (the driver is gone by the report, and the fast unwinder stops
// in its frames), so under ASan what the driver allocates in the calls that list devices
// (vkEnumeratePhysicalDevices, and vkCreateInstance, where the validation layer lists them) is
// not leak-checked.
template <class Call>
VkResult leak_unchecked(Call call) {
#if defined(HYPOTRACK_ASAN)
  __lsan_disable();
  const VkResult result = call();
  __lsan_enable();
  return result;
#else
  return call();
#endif
}

std::string version_string(std::uint32_t v) {
  return fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(v), VK_API_VERSION_MINOR(v), VK_API_VERSION_PATCH(v));
}

const char* type_name(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

// Selection order: discrete > integrated > virtual > CPU (lavapipe) > anything else.
int type_rank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool is_index(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  const char* level = (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) ? "error" : "warning";
  std::string text = fmt::format("vulkan validation {}: {}", level, data && data->pMessage ? data->pMessage : "");
  std::cerr << "hypotrack: " << text << '\n';
  static_cast<MessageLog*>(user)->add(std::move(text));
  return VK_FALSE;   // never abort the call: the test reads the log
}

VkDebugUtilsMessengerCreateInfoEXT messenger_info(MessageLog* log) {
  auto info = make_info<VkDebugUtilsMessengerCreateInfoEXT>(VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT);
  info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  info.pfnUserCallback = on_debug_message;
  info.pUserData = log;
  return info;
}

bool layer_available(const char* name) {
  std::uint32_t count = 0;
  VK_CHECK(vkEnumerateInstanceLayerProperties(&count, nullptr));
  std::vector<VkLayerProperties> layers(count);
  VK_CHECK(vkEnumerateInstanceLayerProperties(&count, layers.data()));
  return std::any_of(layers.begin(), layers.end(), [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

// `log` may be null (no validation).
InstanceObject create_instance(bool validation, MessageLog* log) {
  auto app = make_info<VkApplicationInfo>(VK_STRUCTURE_TYPE_APPLICATION_INFO);
  app.pApplicationName = "hypotrack";
  app.pEngineName = "hypotrack";
  app.apiVersion = VK_API_VERSION_1_2;
  auto info = make_info<VkInstanceCreateInfo>(VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO);
  info.pApplicationInfo = &app;
  std::vector<const char*> layers, extensions;
  VkDebugUtilsMessengerCreateInfoEXT debug = messenger_info(log);
  if (validation) {
    if (!layer_available(kValidationLayer))
      throw Error(fmt::format("the Vulkan validation layer {} is not installed (Debian: vulkan-validationlayers)", kValidationLayer));
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    info.pNext = &debug;   // also reports problems in vkCreateInstance itself
  }
  info.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  VkInstance instance = VK_NULL_HANDLE;
  VK_CHECK(leak_unchecked([&] { return vkCreateInstance(&info, nullptr, &instance); }));
  return InstanceObject(instance);
}

struct Candidate {
  VkPhysicalDevice physical;
  DeviceReport report;
  int rank;
  std::uint32_t queue_family;
};

std::vector<Candidate> rate_devices(VkInstance instance, const ContextOptions& options) {
  std::uint32_t count = 0;
  VK_CHECK(leak_unchecked([&] { return vkEnumeratePhysicalDevices(instance, &count, nullptr); }));
  std::vector<VkPhysicalDevice> physicals(count);
  VK_CHECK(leak_unchecked([&] { return vkEnumeratePhysicalDevices(instance, &count, physicals.data()); }));
  const std::string wanted = lower(options.device);
  std::vector<Candidate> out;
  for (std::uint32_t i = 0; i < count; ++i) {
    VkPhysicalDeviceProperties props{};
    vkGetPhysicalDeviceProperties(physicals[i], &props);
    Candidate c{physicals[i], {}, type_rank(props.deviceType), 0};
    DeviceReport& r = c.report;
    r.index = static_cast<int>(i);
    r.name = props.deviceName;
    r.type = type_name(props.deviceType);
    r.api_version = version_string(props.apiVersion);
    r.max_storage_buffer_range = props.limits.maxStorageBufferRange;
    r.max_shared_memory = props.limits.maxComputeSharedMemorySize;
    r.max_workgroup_count_x = props.limits.maxComputeWorkGroupCount[0];
    if (props.apiVersion >= VK_API_VERSION_1_2) {
      auto driver = make_info<VkPhysicalDeviceDriverProperties>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES);
      auto props2 = make_info<VkPhysicalDeviceProperties2>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2);
      props2.pNext = &driver;
      vkGetPhysicalDeviceProperties2(physicals[i], &props2);
      r.driver = std::string(driver.driverName) + (driver.driverInfo[0] ? std::string(" ") + driver.driverInfo : "");
    }
    std::uint32_t families = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physicals[i], &families, nullptr);
    std::vector<VkQueueFamilyProperties> family(families);
    vkGetPhysicalDeviceQueueFamilyProperties(physicals[i], &families, family.data());
    auto compute = std::find_if(family.begin(), family.end(),
                                [](const VkQueueFamilyProperties& f) { return (f.queueFlags & VK_QUEUE_COMPUTE_BIT) != 0; });
    // The kernel reads through uniform texel buffers and keeps its scratch in a storage texel
    // buffer (render.comp); these formats are mandatory in Vulkan, but say so if a driver differs.
    const char* missing_format = nullptr;
    for (const auto& [format, feature, name] :
         {std::tuple{VK_FORMAT_R32_UINT, VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT, "R32_UINT uniform"},
          std::tuple{VK_FORMAT_R32G32B32A32_UINT, VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT, "R32G32B32A32_UINT uniform"},
          std::tuple{VK_FORMAT_R32G32_UINT, VK_FORMAT_FEATURE_STORAGE_TEXEL_BUFFER_BIT, "R32G32_UINT storage"}}) {
      VkFormatProperties fp{};
      vkGetPhysicalDeviceFormatProperties(physicals[i], format, &fp);
      if ((fp.bufferFeatures & feature) == 0 && missing_format == nullptr) missing_format = name;
    }
    if (props.apiVersion < VK_API_VERSION_1_2) {
      r.reason = fmt::format("rejected: supports Vulkan {} only, 1.2 is required", r.api_version);
    } else if (compute == family.end()) {
      r.reason = "rejected: no queue family supports compute";
    } else if (missing_format != nullptr) {
      r.reason = fmt::format("rejected: no {} texel buffers", missing_format);
    } else {
      r.suitable = true;
      c.queue_family = static_cast<std::uint32_t>(compute - family.begin());
    }
    if (!wanted.empty()) {
      const bool match = is_index(wanted) ? std::to_string(i) == wanted : lower(r.name).find(wanted) != std::string::npos;
      if (!match) {
        r.reason = fmt::format("rejected: not the requested device '{}'", options.device);
        c.rank = -1;
      }
    }
    out.push_back(std::move(c));
  }
  // The best suitable (and requested) device wins; ties go to the lower index.
  Candidate* best = nullptr;
  for (auto& c : out)
    if (c.report.suitable && c.rank >= 0 && (best == nullptr || c.rank > best->rank)) best = &c;
  if (best != nullptr) {
    best->report.chosen = true;
    best->report.reason = options.device.empty()
                              ? fmt::format("chosen: the most capable suitable device ({}; order discrete > integrated > virtual > cpu)", best->report.type)
                              : fmt::format("chosen: matches the requested device '{}'", options.device);
    for (auto& c : out)
      if (&c != best && c.report.suitable && c.rank >= 0)
        c.report.reason = fmt::format("rejected: suitable, but {} ({}) is preferred", best->report.name, best->report.type);
  }
  return out;
}

}  // namespace

void MessageLog::add(std::string message) {
  std::lock_guard lock(mutex_);
  messages_.push_back(std::move(message));
}

std::vector<std::string> MessageLog::messages() const {
  std::lock_guard lock(mutex_);
  return messages_;
}

std::vector<DeviceReport> survey_devices(const ContextOptions& options) {
  InstanceObject instance = create_instance(false, nullptr);
  std::vector<DeviceReport> out;
  for (auto& c : rate_devices(instance.get(), options)) out.push_back(std::move(c.report));
  return out;
}

Context::Context(const ContextOptions& options)
    : log_(std::make_unique<MessageLog>()), lose_after_(options.faults.lost_after_submissions) {
  if (options.faults.fail_creation)
    throw VulkanError(VK_ERROR_INITIALIZATION_FAILED,
                      "Vulkan device creation refused: an injected fault (DeviceFaults::fail_creation)");
  instance_ = create_instance(options.validation, log_.get());
  if (options.validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_.get(), "vkCreateDebugUtilsMessengerEXT"));
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_.get(), "vkDestroyDebugUtilsMessengerEXT"));
    if (create == nullptr || destroy == nullptr) throw Error("VK_EXT_debug_utils is not available");
    VkDebugUtilsMessengerCreateInfoEXT info = messenger_info(log_.get());
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    VK_CHECK(create(instance_.get(), &info, nullptr, &messenger));
    messenger_ = DebugMessengerObject(instance_.get(), messenger, destroy);
  }
  std::vector<Candidate> candidates = rate_devices(instance_.get(), options);
  auto chosen = std::find_if(candidates.begin(), candidates.end(), [](const Candidate& c) { return c.report.chosen; });
  if (chosen == candidates.end()) {
    std::string why = candidates.empty() ? "no Vulkan device is present" : "";
    for (const auto& c : candidates) why += fmt::format("{}[{}] {}: {}", why.empty() ? "" : "; ", c.report.index, c.report.name, c.report.reason);
    throw VulkanError(VK_ERROR_INITIALIZATION_FAILED, "no usable Vulkan device: " + why);
  }
  physical_ = chosen->physical;
  report_ = chosen->report;
  queue_family_ = chosen->queue_family;
  vkGetPhysicalDeviceProperties(physical_, &properties_);
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
  auto subgroup = make_info<VkPhysicalDeviceSubgroupProperties>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES);
  auto properties2 = make_info<VkPhysicalDeviceProperties2>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2);
  properties2.pNext = &subgroup;
  vkGetPhysicalDeviceProperties2(physical_, &properties2);
  subgroup_size_ = subgroup.subgroupSize;

  const float priority = 1.0f;
  auto queue = make_info<VkDeviceQueueCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO);
  queue.queueFamilyIndex = queue_family_;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;
  auto info = make_info<VkDeviceCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO);
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue;
  // Pipeline statistics (registers, ...) where the driver offers them: gpu-check reports them.
  std::uint32_t extension_count = 0;
  VK_CHECK(vkEnumerateDeviceExtensionProperties(physical_, nullptr, &extension_count, nullptr));
  std::vector<VkExtensionProperties> extensions(extension_count);
  VK_CHECK(vkEnumerateDeviceExtensionProperties(physical_, nullptr, &extension_count, extensions.data()));
  auto statistics = make_info<VkPhysicalDevicePipelineExecutablePropertiesFeaturesKHR>(
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PIPELINE_EXECUTABLE_PROPERTIES_FEATURES_KHR);
  if (std::any_of(extensions.begin(), extensions.end(), [](const VkExtensionProperties& e) {
        return std::strcmp(e.extensionName, VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME) == 0;
      })) {
    auto features = make_info<VkPhysicalDeviceFeatures2>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2);
    features.pNext = &statistics;
    vkGetPhysicalDeviceFeatures2(physical_, &features);
    pipeline_statistics_ = statistics.pipelineExecutableInfo == VK_TRUE;
  }
  const char* statistics_extension = VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME;
  if (pipeline_statistics_) {
    statistics.pipelineExecutableInfo = VK_TRUE;
    info.pNext = &statistics;
    info.enabledExtensionCount = 1;
    info.ppEnabledExtensionNames = &statistics_extension;
  }
  VkDevice device = VK_NULL_HANDLE;
  VK_CHECK(vkCreateDevice(physical_, &info, nullptr, &device));
  device_ = DeviceHandleObject(device);
  vkGetDeviceQueue(device, queue_family_, 0, &queue_);

  auto pool = make_info<VkCommandPoolCreateInfo>(VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO);
  pool.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
  pool.queueFamilyIndex = queue_family_;
  VkCommandPool handle = VK_NULL_HANDLE;
  VK_CHECK(vkCreateCommandPool(device, &pool, nullptr, &handle));
  pool_ = CommandPoolObject(device, handle);
}

Context::~Context() = default;

std::uint32_t Context::memory_type(std::uint32_t type_bits, MemoryUse use) const {
  const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  // Candidates in order of preference; the first memory type matching one wins.
  std::vector<VkMemoryPropertyFlags> wanted;
  switch (use) {
    case MemoryUse::Device: wanted = {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0}; break;
    case MemoryUse::Upload: wanted = {host}; break;
    case MemoryUse::Readback: wanted = {host | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, host}; break;
  }
  for (VkMemoryPropertyFlags flags : wanted)
    for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
      if ((type_bits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags) return i;
  throw Error(fmt::format("Vulkan device {} has no memory type for this buffer", report_.name));
}

std::shared_ptr<Buffer> Context::create_buffer(VkDeviceSize size, MemoryUse use) const {
  auto out = std::make_shared<Buffer>();
  out->size = std::max<VkDeviceSize>(size, 16);
  auto info = make_info<VkBufferCreateInfo>(VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO);
  info.size = out->size;
  info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
               VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT |
               VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer buffer = VK_NULL_HANDLE;
  VK_CHECK(vkCreateBuffer(device(), &info, nullptr, &buffer));
  out->buffer = BufferObject(device(), buffer);
  VkMemoryRequirements req{};
  vkGetBufferMemoryRequirements(device(), buffer, &req);
  auto alloc = make_info<VkMemoryAllocateInfo>(VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO);
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = memory_type(req.memoryTypeBits, use);
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VK_CHECK(vkAllocateMemory(device(), &alloc, nullptr, &memory));
  out->memory = MemoryObject(device(), memory);
  VK_CHECK(vkBindBufferMemory(device(), buffer, memory, 0));
  const VkMemoryPropertyFlags flags = memory_.memoryTypes[alloc.memoryTypeIndex].propertyFlags;
  // Device buffers are mapped too where the memory allows it (lavapipe, integrated GPUs,
  // resizable BAR), which saves a staging copy when the host asks for labels or histograms.
  if ((flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) && (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT))
    VK_CHECK(vkMapMemory(device(), memory, 0, VK_WHOLE_SIZE, 0, &out->mapped));
  return out;
}

ShaderModuleObject Context::create_shader(std::span<const std::uint32_t> spirv) const {
  auto info = make_info<VkShaderModuleCreateInfo>(VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO);
  info.codeSize = spirv.size_bytes();
  info.pCode = spirv.data();
  VkShaderModule module = VK_NULL_HANDLE;
  VK_CHECK(vkCreateShaderModule(device(), &info, nullptr, &module));
  return ShaderModuleObject(device(), module);
}

VkCommandBuffer Context::begin_commands() const {
  auto alloc = make_info<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
  alloc.commandPool = pool_.get();
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkCommandBuffer commands = VK_NULL_HANDLE;
  {
    std::lock_guard lock(pool_mutex_);
    VK_CHECK(vkAllocateCommandBuffers(device(), &alloc, &commands));
  }
  auto begin = make_info<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(commands, &begin));
  return commands;
}

void Context::free_commands(VkCommandBuffer commands) const {
  std::lock_guard lock(pool_mutex_);
  vkFreeCommandBuffers(device(), pool_.get(), 1, &commands);
}

Submission Context::end_and_submit(VkCommandBuffer commands, std::vector<std::shared_ptr<const Buffer>> keep_alive) const {
  auto fence_info = make_info<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
  VkFence fence = VK_NULL_HANDLE;
  try {
    VK_CHECK(vkEndCommandBuffer(commands));
    VK_CHECK(vkCreateFence(device(), &fence_info, nullptr, &fence));
  } catch (...) {
    free_commands(commands);
    throw;
  }
  FenceObject owned(device(), fence);
  auto submit = make_info<VkSubmitInfo>(VK_STRUCTURE_TYPE_SUBMIT_INFO);
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &commands;
  if (const VkResult result = vkQueueSubmit(queue_, 1, &submit, fence); result < 0) {
    free_commands(commands);   // never submitted: no fence to wait for
    throw_vk_error(result, "vkQueueSubmit(queue, 1, &submit, fence)", __FILE__, __LINE__);
  }
  return Submission(*this, commands, std::move(owned), std::move(keep_alive));
}

Submission::Submission(const Context& context, VkCommandBuffer commands, FenceObject fence,
                       std::vector<std::shared_ptr<const Buffer>> keep_alive)
    : context_(&context), commands_(commands), fence_(std::move(fence)), keep_alive_(std::move(keep_alive)) {}

void Submission::wait() {
  if (done_) return;
  VkFence fence = fence_.get();
  const VkResult result = vkWaitForFences(context_->device(), 1, &fence, VK_TRUE, UINT64_MAX);
  done_ = true;   // signalled or lost: either way nothing of ours is still in use
  if (result < 0) throw_vk_error(result, "vkWaitForFences(submission)", __FILE__, __LINE__);
  if (context_->inject_device_loss())
    throw_vk_error(VK_ERROR_DEVICE_LOST,
                   "vkWaitForFences(submission) [an injected fault: DeviceFaults::lost_after_submissions]", __FILE__,
                   __LINE__);
}

Submission::~Submission() {
  if (fence_ && !done_) {
    VkFence fence = fence_.get();
    vkWaitForFences(context_->device(), 1, &fence, VK_TRUE, UINT64_MAX);   // errors: the device is gone anyway
  }
  if (fence_) context_->free_commands(commands_);
}

}  // namespace hypotrack::vk
