// The Vulkan compute renderer: host-side batch preparation (batch_setup, shared with Embree, so
// both ray-cast the same floats), chunking by device limits (dispatch_plan), one dispatch of
// render.comp per chunk; make_vulkan_renderer puts it in front of Embree (FallbackRenderer).
// docs/vulkan.md explains the design.
#include "render/vulkan/vulkan_renderer.hpp"

#include <fmt/format.h>
#include <xmmintrin.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/render/fallback_renderer.hpp"
#include "render/bhattacharyya_fixed.hpp"
#include "render/cpu_reduction.hpp"
#include "render/vulkan/dispatch_plan.hpp"
#include "render/vulkan/kernel_params.hpp"
#include "render/vulkan/vk_check.hpp"
#include "render/vulkan/vk_context.hpp"
#include "shaders/render.spv.h"

namespace hypotrack {
namespace vk {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr std::size_t kMaxBinList = 1024;   // the benchmark workload occupies about 170 (160×120) to 330 (640×480)

// render.comp's specialisation constants: group capacity, shared histogram words, bin-list
// capacity, row capacity, workgroup size, whether the kernel reduces (VkBool32).
constexpr std::uint32_t kSpecConstants = 6;
using SpecConstants = std::array<std::uint32_t, kSpecConstants>;

enum Binding : std::uint32_t {
  kPrimitives, kInstances, kFootprints, kItems, kViews, kPixels, kRegionTable, kSqrtReference, kSurface, kHistograms,
  kResults, kBindingCount
};

// Read-only bindings are uniform texel buffers and the (label, depth) scratch a storage texel
// buffer (render.comp says why): structures as RGBA32UI texels, flat arrays as R32UI, the
// scratch as RG32UI. The rest are storage buffers.
constexpr bool texel_binding(std::uint32_t b) { return b <= kSurface; }
constexpr VkFormat texel_format(std::uint32_t b) {
  return b == kSurface ? VK_FORMAT_R32G32_UINT : b <= kViews ? VK_FORMAT_R32G32B32A32_UINT : VK_FORMAT_R32_UINT;
}
constexpr VkDeviceSize texel_bytes(std::uint32_t b) { return b == kSurface ? 8 : b <= kViews ? 16 : 4; }
constexpr VkDescriptorType descriptor_type(std::uint32_t b) {
  return b == kSurface ? VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER
         : texel_binding(b) ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER
                            : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

constexpr MemoryUse binding_use(std::uint32_t b) {
  return b == kSurface || b == kHistograms ? MemoryUse::Device
         : b == kResults                                ? MemoryUse::Readback
                                                        : MemoryUse::Upload;
}

// Shared arrays are sized by specialisation constants: powers of two keep the pipelines few.
std::uint32_t capacity(int count) {
  std::uint32_t cap = 16;
  while (cap < static_cast<std::uint32_t>(count)) cap *= 2;
  return cap;
}

// Mesa's llvmpipe (lavapipe) counts the loop iterations an invocation runs, over all the loops
// of the shader together, and silently leaves every loop once 65535 have run
// (LP_MAX_TGSI_LOOP_ITERATIONS, gallivm's loop limiter): a large ROI would be reduced in part.
// The workgroup grows until its invocations stay under the budget; beyond the largest, the
// request is refused.
constexpr std::uint64_t kLlvmpipeLoopBudget = 65535;
constexpr std::uint64_t kTileCols = 4;   // render.comp's COLS: invocations per tile row

// An upper bound on the loop iterations (each loop's exits counted too) one invocation of
// render.comp runs for one item with `wg` invocations per workgroup; the loops there, in order
// (without `reduce`, the kernel's REDUCE = false, only the render's).
std::uint64_t loop_iterations(const Roi& roi, const PartInstance* parts, int P, int G, std::uint32_t wg,
                              std::uint32_t bin_list_cap, bool per_pixel_bc, bool reduce) {
  const std::uint64_t rows_at_once = wg / kTileCols, rw = roi.width(), rh = roi.height();
  auto passes = [](std::uint64_t n, std::uint64_t step) { return (n + step - 1) / step + 1; };
  std::uint64_t n = (P + 1) + (P + 3);                                    // part kinds, part masks
  for (int p = 0; p < P; ++p) {
    const PartInstance& inst = parts[p];
    const std::uint64_t w = std::clamp(std::min(inst.x1, roi.x1) - std::max(inst.x0, roi.x0), 0, roi.width());
    const std::uint64_t h = std::clamp(std::min(inst.y1, roi.y1) - std::max(inst.y0, roi.y0), 0, roi.height());
    n += passes(h, rows_at_once) * (9 + passes(w, kTileCols));             // rows, footprint edges, span
  }
  if (!reduce) return n;
  const std::uint64_t hist = passes(static_cast<std::uint64_t>(G) * kColourBins, wg);
  n += 2 * passes(G, wg) + hist + passes(rh, wg);                         // clearing shared memory, results
  const std::uint64_t roi_rows = passes(rh, rows_at_once), roi_cols = passes(rw, kTileCols);
  n += (per_pixel_bc ? 2 : 1) * roi_rows * roi_cols;                      // reduce, per-pixel BC
  n += 3 * std::max(hist, passes(bin_list_cap, wg));                      // group counts, BC, histogram copy
  return n;
}

// The smallest workgroup: kWorkgroupSize invocations on a GPU; one subgroup on a CPU device.
// lavapipe runs a workgroup's subgroups (8 lanes on AVX2) one after another, so each further
// subgroup only adds its own masked passes: per part the set-up, at least one pass of each loop
// and the exits. One subgroup of 8 instead of eight took 0.64–0.83× the CPU time (docs/performance.md).
std::uint32_t smallest_workgroup(const Context& context) {
  if (context.type() != VK_PHYSICAL_DEVICE_TYPE_CPU) return kWorkgroupSize;
  return std::clamp(std::bit_ceil(context.subgroup_size()), kMinWorkgroup, kWorkgroupSize);
}

// VulkanOptions::reductions with Automatic resolved: the host on a CPU device. lavapipe compiles
// every atomic and shared-memory access to a scalar loop over its 8 lanes, while the CPU
// backends' reduction (cpu_reduction.cpp) works on row bit masks.
bool reduce_on_host(VulkanOptions::Reductions choice, const Context& context) {
  if (choice == VulkanOptions::Reductions::Automatic) return context.type() == VK_PHYSICAL_DEVICE_TYPE_CPU;
  return choice == VulkanOptions::Reductions::Host;
}

// The labels of `area` (label, depth bits) pairs, four at a time (the even words of two SSE loads).
void split_labels(const std::uint32_t* pairs, std::size_t area, std::uint32_t* labels) {
  std::size_t k = 0;
  for (; k + 4 <= area; k += 4) {
    const __m128 a = _mm_loadu_ps(reinterpret_cast<const float*>(pairs + 2 * k));
    const __m128 b = _mm_loadu_ps(reinterpret_cast<const float*>(pairs + 2 * k + 4));
    _mm_storeu_ps(reinterpret_cast<float*>(labels + k), _mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)));
  }
  for (; k < area; ++k) labels[k] = pairs[2 * k];
}

class VulkanRenderer final : public Renderer {
public:
  VulkanRenderer(const RendererOptions& options, const VulkanOptions& vulkan)
      : vulkan_(vulkan),
        context_(std::make_unique<Context>(ContextOptions{options.device, options.validation, options.faults})),
        host_reduce_(reduce_on_host(vulkan.reductions, *context_)),
        oom_items_(options.faults.out_of_memory_above_items),
        arena_(options.threads > 0 ? options.threads : tbb::task_arena::automatic) {
    const VkDevice dev = context_->device();
    std::array<VkDescriptorSetLayoutBinding, kBindingCount> bindings{};
    for (std::uint32_t b = 0; b < kBindingCount; ++b)
      bindings[b] = {b, descriptor_type(b), 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    auto set_info = make_info<VkDescriptorSetLayoutCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO);
    set_info.bindingCount = kBindingCount;
    set_info.pBindings = bindings.data();
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VK_CHECK(vkCreateDescriptorSetLayout(dev, &set_info, nullptr, &set_layout));
    set_layout_ = DescriptorSetLayoutObject(dev, set_layout);

    VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(RenderKernelParams)};
    auto layout_info = make_info<VkPipelineLayoutCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO);
    layout_info.setLayoutCount = 1;
    layout_info.pSetLayouts = &set_layout;
    layout_info.pushConstantRangeCount = 1;
    layout_info.pPushConstantRanges = &push;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VK_CHECK(vkCreatePipelineLayout(dev, &layout_info, nullptr, &layout));
    pipeline_layout_ = PipelineLayoutObject(dev, layout);

    const std::array<VkDescriptorPoolSize, 3> pool_sizes{{{VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, kSurface},
                                                          {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, 1},
                                                          {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kBindingCount - kSurface - 1}}};
    auto pool_info = make_info<VkDescriptorPoolCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO);
    pool_info.maxSets = 1;
    pool_info.poolSizeCount = static_cast<std::uint32_t>(pool_sizes.size());
    pool_info.pPoolSizes = pool_sizes.data();
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VK_CHECK(vkCreateDescriptorPool(dev, &pool_info, nullptr, &pool));
    pool_ = DescriptorPoolObject(dev, pool);
    auto alloc = make_info<VkDescriptorSetAllocateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO);
    alloc.descriptorPool = pool;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &set_layout;
    VK_CHECK(vkAllocateDescriptorSets(dev, &alloc, &set_));   // freed with the pool

    shader_ = context_->create_shader(shaders::render_spv);
    for (std::uint32_t b = 0; b < kBindingCount; ++b) buffers_[b] = context_->create_buffer(16, binding_use(b));
  }

  std::string_view backend() const override { return "vulkan"; }
  std::string device() const override { return context_->device_name(); }
  std::vector<std::string> validation_messages() const override { return context_->messages().messages(); }
  const std::optional<VulkanKernelInfo>& kernel_info() const { return kernel_info_; }

  void render(const BatchRequest& request, BatchResult& result) override;

private:
  struct Plan {
    std::uint32_t flags = 0;
    int groups = 0;
    std::uint32_t result_stride = 0;
    std::size_t hist_words = 0;   // per item, in the global scratch (0: none there)
    bool host_reduce = false;     // the kernel only renders; reduce_item runs on the host
  };
  void render_chunks(const BatchRequest& request, BatchResult& result);
  void reduce_chunk_on_host(const BatchRequest& request, std::size_t begin, std::size_t end,
                            const std::uint32_t* surface, std::uint32_t* rezero, BatchResult& result);

  VkPipeline pipeline(const SpecConstants& constants);
  std::vector<std::pair<std::string, std::string>> statistics(VkPipeline pipe) const;
  std::uint32_t workgroup_size(int G, std::uint32_t bin_list_cap, bool per_pixel_bc, bool reduce) const;
  void ensure(std::uint32_t binding, VkDeviceSize bytes);
  void update_descriptors();
  void upload_frame(const BatchRequest& request, const RegionGroups& groups);
  void run_chunk(const BatchRequest& request, const Plan& plan, VkPipeline pipe, std::size_t begin,
                 std::size_t end, std::size_t pixels, BatchResult& result);

  VulkanOptions vulkan_;
  std::unique_ptr<Context> context_;
  bool host_reduce_;   // reduce_on_host(): the kernel only renders
  // The injected fault DeviceFaults::out_of_memory_above_items = K: a chunk of more than K items
  // fails as vkAllocateMemory does when the device is out of memory.
  std::optional<std::size_t> oom_items_;
  std::size_t chunk_items_ = 0;   // items per chunk of the last render, at most its item count
  ShaderModuleObject shader_;
  DescriptorSetLayoutObject set_layout_;
  PipelineLayoutObject pipeline_layout_;
  DescriptorPoolObject pool_;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  std::map<SpecConstants, PipelineObject> pipelines_;   // by specialisation constants
  std::map<SpecConstants, std::vector<std::pair<std::string, std::string>>> pipeline_statistics_;
  std::array<std::shared_ptr<Buffer>, kBindingCount> buffers_;
  std::array<BufferViewObject, kBindingCount> views_;   // texel bindings only
  std::shared_ptr<Buffer> staging_;     // readback of device buffers that cannot be mapped
  bool descriptors_dirty_ = true;
  bool histograms_dirty_ = true;        // the global histogram scratch is not known to be zero
  std::size_t surface_zero_pixels_ = 0;  // leading pixels of the (label, depth) scratch known to be zero
  PreparedBatch prepared_;
  std::vector<std::uint32_t> item_label_base_;
  std::optional<VulkanKernelInfo> kernel_info_;   // of the last render
  render_detail::ReductionPlan reduction_plan_;   // the result layout; the host reductions
  struct HostScratch {
    std::vector<std::uint32_t> labels;
    std::vector<float> depth;
    render_detail::ReductionScratch reduction;
  };
  tbb::enumerable_thread_specific<HostScratch> host_scratch_;
  tbb::task_arena arena_;
};

// One pipeline per combination of specialisation constants (SpecConstants).
VkPipeline VulkanRenderer::pipeline(const SpecConstants& values) {
  if (auto it = pipelines_.find(values); it != pipelines_.end()) return it->second.get();
  std::array<VkSpecializationMapEntry, kSpecConstants> entries{};
  for (std::uint32_t k = 0; k < kSpecConstants; ++k) entries[k] = {k, 4 * k, 4};
  VkSpecializationInfo spec{kSpecConstants, entries.data(), sizeof(values), values.data()};
  auto info = make_info<VkComputePipelineCreateInfo>(VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO);
  info.stage = make_info<VkPipelineShaderStageCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO);
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = shader_.get();
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = &spec;
  info.layout = pipeline_layout_.get();
  if (context_->pipeline_statistics()) info.flags |= VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR;
  VkPipeline pipe = VK_NULL_HANDLE;
  VK_CHECK(vkCreateComputePipelines(context_->device(), VK_NULL_HANDLE, 1, &info, nullptr, &pipe));
  pipeline_statistics_[values] = statistics(pipe);
  return pipelines_.emplace(values, PipelineObject(context_->device(), pipe)).first->second.get();
}

// The driver's statistics of the pipeline's first executable (registers, spills, ...).
std::vector<std::pair<std::string, std::string>> VulkanRenderer::statistics(VkPipeline pipe) const {
  std::vector<std::pair<std::string, std::string>> out;
  if (!context_->pipeline_statistics()) return out;
  const VkDevice dev = context_->device();
  auto get = reinterpret_cast<PFN_vkGetPipelineExecutableStatisticsKHR>(
      vkGetDeviceProcAddr(dev, "vkGetPipelineExecutableStatisticsKHR"));
  if (get == nullptr) return out;
  auto executable = make_info<VkPipelineExecutableInfoKHR>(VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_INFO_KHR);
  executable.pipeline = pipe;
  executable.executableIndex = 0;
  std::uint32_t count = 0;
  VK_CHECK(get(dev, &executable, &count, nullptr));
  std::vector<VkPipelineExecutableStatisticKHR> stats(
      count, make_info<VkPipelineExecutableStatisticKHR>(VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_STATISTIC_KHR));
  VK_CHECK(get(dev, &executable, &count, stats.data()));
  for (const VkPipelineExecutableStatisticKHR& st : stats) {
    std::string value;
    switch (st.format) {
      case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_BOOL32_KHR: value = st.value.b32 ? "true" : "false"; break;
      case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_INT64_KHR: value = std::to_string(st.value.i64); break;
      case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_UINT64_KHR: value = std::to_string(st.value.u64); break;
      default: value = fmt::format("{}", st.value.f64); break;
    }
    out.emplace_back(st.name, value);
  }
  return out;
}

// smallest_workgroup() invocations, doubled while some item's loops would exceed llvmpipe's budget;
// other devices have no such budget, but the same rule keeps them on the same kernels.
std::uint32_t VulkanRenderer::workgroup_size(int G, std::uint32_t bin_list_cap, bool per_pixel_bc, bool reduce) const {
  const VkPhysicalDeviceLimits& limits = context_->limits();
  const std::uint32_t largest =
      std::min({limits.maxComputeWorkGroupInvocations, limits.maxComputeWorkGroupSize[0], std::uint32_t{1024}});
  const std::size_t items = prepared_.rois.size();
  std::uint32_t wg = vulkan_.min_workgroup ? std::min(vulkan_.min_workgroup, largest) : smallest_workgroup(*context_);
  std::size_t worst = 0;
  std::uint64_t worst_iterations = 0;
  for (;;) {
    worst_iterations = 0;
    for (std::size_t i = 0; i < items; ++i) {
      const std::uint64_t n = loop_iterations(prepared_.rois[i], prepared_.instances.data() + i * prepared_.parts,
                                              prepared_.parts, G, wg, bin_list_cap, per_pixel_bc, reduce);
      if (n > worst_iterations) worst_iterations = n, worst = i;
    }
    if (worst_iterations <= kLlvmpipeLoopBudget || wg * 2 > largest) break;
    wg *= 2;
  }
  if (worst_iterations > kLlvmpipeLoopBudget && context_->report().driver.rfind("llvmpipe", 0) == 0)
    throw Error(fmt::format("Vulkan renderer: the {}x{}-pixel region of interest of item {} needs up to {} loop "
                            "iterations per invocation with {}-invocation workgroups; device {} (llvmpipe) stops "
                            "every loop after {}: use a smaller image or the Embree renderer",
                            prepared_.rois[worst].width(), prepared_.rois[worst].height(), worst, worst_iterations, wg,
                            context_->device_name(), kLlvmpipeLoopBudget));
  return wg;
}

void VulkanRenderer::ensure(std::uint32_t binding, VkDeviceSize bytes) {
  if (buffers_[binding]->size >= bytes) return;
  // Grow by half again so a slowly growing batch does not reallocate every call.
  buffers_[binding] = context_->create_buffer(std::max(bytes, buffers_[binding]->size * 3 / 2), binding_use(binding));
  descriptors_dirty_ = true;
  if (binding == kHistograms) histograms_dirty_ = true;
  if (binding == kSurface) surface_zero_pixels_ = 0;
}

void VulkanRenderer::update_descriptors() {
  if (!descriptors_dirty_) return;
  std::array<VkDescriptorBufferInfo, kBindingCount> infos{};
  std::array<VkBufferView, kBindingCount> texel_views{};
  std::array<VkWriteDescriptorSet, kBindingCount> writes{};
  for (std::uint32_t b = 0; b < kBindingCount; ++b) {
    writes[b] = make_info<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET);
    writes[b].dstSet = set_;
    writes[b].dstBinding = b;
    writes[b].descriptorCount = 1;
    writes[b].descriptorType = descriptor_type(b);
    if (texel_binding(b)) {
      // The view covers whole texels only; the chunking keeps every range within maxTexelBufferElements.
      auto info = make_info<VkBufferViewCreateInfo>(VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO);
      info.buffer = buffers_[b]->buffer.get();
      info.format = texel_format(b);
      info.range = std::min<VkDeviceSize>(buffers_[b]->size / texel_bytes(b),
                                          context_->limits().maxTexelBufferElements) * texel_bytes(b);
      VkBufferView view = VK_NULL_HANDLE;
      VK_CHECK(vkCreateBufferView(context_->device(), &info, nullptr, &view));
      views_[b] = BufferViewObject(context_->device(), view);
      texel_views[b] = view;
      writes[b].pTexelBufferView = &texel_views[b];
    } else {
      infos[b] = {buffers_[b]->buffer.get(), 0, VK_WHOLE_SIZE};
      writes[b].pBufferInfo = &infos[b];
    }
  }
  vkUpdateDescriptorSets(context_->device(), kBindingCount, writes.data(), 0, nullptr);
  descriptors_dirty_ = false;
}

// Per-call data that every chunk shares: primitives, views, packed observations, the region →
// group table and the square roots of the reference histograms.
void VulkanRenderer::upload_frame(const BatchRequest& request, const RegionGroups& groups) {
  const BodyModel& body = *request.body;
  const int P = prepared_.parts;
  ensure(kPrimitives, sizeof(PrimitiveParams) * P);
  std::memcpy(buffers_[kPrimitives]->mapped, prepared_.primitives.data(), sizeof(PrimitiveParams) * P);

  const int V = prepared_.views;
  ensure(kViews, sizeof(ViewGpu) * V);
  std::size_t pixel_total = 0;
  for (int v = 0; v < V; ++v) {
    const ViewParams& src = prepared_.view(v);
    ViewGpu& dst = buffers_[kViews]->data<ViewGpu>()[v];
    dst = {src.scale_x, src.offset_x, src.scale_y, src.offset_y, src.orthographic, src.width, src.height,
           static_cast<std::uint32_t>(pixel_total)};
    pixel_total += static_cast<std::size_t>(src.width) * static_cast<std::size_t>(src.height);
  }
  // The observations and the two scratch buffers must fit in half the largest heap.
  const VkDeviceSize need = sizeof(std::uint32_t) * pixel_total + 2 * kScratchBudget, heap = context_->largest_heap();
  if (need > heap / 2)
    throw Error(fmt::format("Vulkan renderer: {} views of {} pixels in all need {} MiB of device memory, more than half "
                            "the {} MiB heap of device {}",
                            V, pixel_total, need >> 20, heap >> 20, context_->device_name()));
  if (!request.observations.empty()) {
    if (pixel_total > context_->limits().maxTexelBufferElements)
      throw Error(fmt::format("Vulkan renderer: {} observation pixels exceed the {} texels of a texel buffer on device {}",
                              pixel_total, context_->limits().maxTexelBufferElements, context_->device_name()));
    ensure(kPixels, sizeof(std::uint32_t) * pixel_total);
    std::uint32_t* out = buffers_[kPixels]->data<std::uint32_t>();
    for (const ViewObservation& obs : request.observations) {
      const std::size_t n = obs.bins.size();
      const bool edges = !obs.edge_distance.empty();
      for (std::size_t i = 0; i < n; ++i)
        out[i] = std::uint32_t{obs.bins[i]} | (std::uint32_t{obs.foreground[i]} << kBinBits) |
                 (edges ? std::uint32_t{obs.edge_distance[i]} << (kBinBits + 8) : 0u);
      out += n;
    }
  }
  const std::size_t regions = groups.group_of.size();
  ensure(kRegionTable, sizeof(std::uint32_t) * (P + regions));
  std::uint32_t* table = buffers_[kRegionTable]->data<std::uint32_t>();
  for (int p = 0; p < P; ++p) table[p] = static_cast<std::uint32_t>(body.region_base(p));
  for (std::size_t r = 0; r < regions; ++r) table[P + r] = groups.group_of[r];
  if (!request.reference.empty()) {
    ensure(kSqrtReference, sizeof(float) * request.reference.size());
    float* out = buffers_[kSqrtReference]->data<float>();
    for (std::size_t i = 0; i < request.reference.size(); ++i) out[i] = std::sqrt(request.reference[i]);
  }
}

// Out of device memory: smaller chunks need smaller buffers, so the chunks halve (for this and
// every later batch) until they fit; at one item it is a device failure like any other.
void VulkanRenderer::render(const BatchRequest& request, BatchResult& result) {
  for (;;) {
    try {
      render_chunks(request, result);
      return;
    } catch (const VulkanError& e) {
      if (e.result() != VK_ERROR_OUT_OF_DEVICE_MEMORY || chunk_items_ <= 1) throw;
      std::cerr << "hypotrack: Vulkan out of device memory (" << e.what() << "); splitting the batch into chunks of "
                << chunk_items_ / 2 << " items\n";
      vulkan_.max_chunk_items = chunk_items_ / 2;
    }
  }
}

void VulkanRenderer::render_chunks(const BatchRequest& request, BatchResult& result) {
  auto t0 = Clock::now();
  prepare_batch(request, prepared_);
  const RegionGroups default_groups = request.groups ? RegionGroups{} : groups_per_part(*request.body);
  const RegionGroups& groups = request.groups ? *request.groups : default_groups;
  const int H = prepared_.hypotheses, V = prepared_.views, P = prepared_.parts, G = groups.group_count;
  const std::size_t items = static_cast<std::size_t>(H) * V;
  const VkPhysicalDeviceLimits& limits = context_->limits();
  if (P > kMaxParts)
    throw Error(fmt::format("Vulkan renderer: the body has {} parts; this backend handles at most {}", P, kMaxParts));

  Plan plan;
  plan.groups = G;
  plan.result_stride = kResultHeader + 2 * static_cast<std::uint32_t>(G);
  const bool observed = !request.observations.empty();
  const bool reference = observed && !request.reference.empty();
  const bool keep_hist = observed && request.outputs.histograms;
  if (observed) plan.flags |= kFlagObservation;
  if (observed && std::all_of(request.observations.begin(), request.observations.end(),
                              [](const ViewObservation& o) { return !o.edge_distance.empty(); }))
    plan.flags |= kFlagEdges;
  if (reference) plan.flags |= kFlagReference;
  if (reference || keep_hist) plan.flags |= kFlagHistograms;
  if (keep_hist) plan.flags |= kFlagKeepHistograms;
  if (request.outputs.depth) plan.flags |= kFlagDepth;

  // Shared memory: group counts and Bhattacharyya sums always; histograms when they fit.
  const std::uint32_t group_cap = capacity(G);
  // group counts, Bhattacharyya sums, 8 silhouette words, the bin-list count and one list entry.
  const std::size_t shared_base = (2 * group_cap + 8 + 2) * sizeof(std::uint32_t);
  if (shared_base > limits.maxComputeSharedMemorySize)
    throw Error(fmt::format("{} groups need {} bytes of shared memory; Vulkan device {} has {}", G, shared_base,
                            context_->device_name(), limits.maxComputeSharedMemorySize));
  const std::size_t hist_words = static_cast<std::size_t>(G) * kColourBins;
  const bool shared_hist = (plan.flags & kFlagHistograms) &&
                           shared_base + hist_words * sizeof(std::uint32_t) <= limits.maxComputeSharedMemorySize;
  if (shared_hist) plan.flags |= kFlagSharedHistograms;
  plan.hist_words = (plan.flags & kFlagHistograms) && (!shared_hist || keep_hist) ? hist_words : 0;
  // The occupied-bin list takes what shared memory is left, up to kMaxBinList entries (more
  // would only cost occupancy on a GPU); an item with more occupied bins falls back to a pass
  // over its pixels.
  const std::size_t shared_used =
      shared_base - sizeof(std::uint32_t) + (shared_hist ? hist_words * sizeof(std::uint32_t) : 0);
  const std::size_t list_limit = vulkan_.max_bin_list ? std::min(vulkan_.max_bin_list, kMaxBinList) : kMaxBinList;
  const auto bin_list_cap = static_cast<std::uint32_t>(
      std::clamp<std::size_t>((limits.maxComputeSharedMemorySize - shared_used) / sizeof(std::uint32_t), 1, list_limit));
  // Per ROI row the union of the footprint spans, so that the reduction skips background at
  // the sides of the body: when two words per row of the tallest view fit beside the rest.
  int tallest = 1;
  for (int v = 0; v < V; ++v) tallest = std::max(tallest, prepared_.view(v).height);
  std::uint32_t row_cap = capacity(tallest);
  if (shared_used + bin_list_cap * sizeof(std::uint32_t) + 2 * row_cap * sizeof(std::int32_t) <=
      limits.maxComputeSharedMemorySize)
    plan.flags |= kFlagRowSpans;
  else
    row_cap = 1;
  plan.host_reduce = host_reduce_;
  if (plan.host_reduce) {
    plan.flags &= ~kFlagRowSpans;
    plan.hist_words = 0;
  }
  const SpecConstants constants{group_cap, shared_hist ? static_cast<std::uint32_t>(hist_words) : 1u,
                                bin_list_cap, row_cap,
                                workgroup_size(G, bin_list_cap, reference && !shared_hist && !keep_hist,
                                               !plan.host_reduce),
                                plan.host_reduce ? 0u : 1u};
  VkPipeline pipe = pipeline(constants);
  kernel_info_ = VulkanKernelInfo{
      constants[4], limits.maxComputeWorkGroupInvocations,
      shared_used + bin_list_cap * sizeof(std::uint32_t) + (plan.flags & kFlagRowSpans ? 2 * row_cap * sizeof(std::int32_t) : 0),
      limits.maxComputeSharedMemorySize, plan.host_reduce, pipeline_statistics_[constants]};

  upload_frame(request, groups);

  // Sized as the CPU backends size it; the host reductions fill it in as they do.
  reduction_plan_.setup(request, prepared_);
  render_detail::prepare_result(reduction_plan_, "vulkan", context_->device_name(), result);
  if (!plan.host_reduce) {   // the kernel's path writes only the ROIs of the images
    std::fill(result.labels.begin(), result.labels.end(), 0u);
    std::fill(result.depth.begin(), result.depth.end(), 0.0f);
  }
  result.stages.upload_ms = ms_since(t0);

  const DispatchLimits dispatch_limits{limits.maxStorageBufferRange, limits.maxTexelBufferElements,
                                       limits.maxComputeWorkGroupCount[0]};
  const DispatchSizes sizes{P, plan.result_stride, plan.hist_words, vulkan_.max_chunk_items, vulkan_.max_chunk_pixels};
  const DispatchPlan dispatch = plan_dispatches(dispatch_limits, sizes, prepared_.rois);
  if (dispatch.too_large)
    throw Error(fmt::format("Vulkan renderer: the region of interest of item {} has {} pixels, more than the "
                            "label scratch of {} pixels that device {} allows",
                            *dispatch.too_large, prepared_.rois[*dispatch.too_large].area(), dispatch.max_pixels,
                            context_->device_name()));
  chunk_items_ = std::min(dispatch.max_items, items);
  for (const DispatchChunk& chunk : dispatch.chunks)
    run_chunk(request, plan, pipe, chunk.begin, chunk.end, chunk.pixels, result);
}

void VulkanRenderer::run_chunk(const BatchRequest& request, const Plan& plan, VkPipeline pipe, std::size_t begin,
                               std::size_t end, std::size_t pixels, BatchResult& result) {
  auto t0 = Clock::now();
  const int V = prepared_.views, P = prepared_.parts, G = plan.groups;
  const std::size_t n = end - begin;
  if (oom_items_ && n > *oom_items_)
    throw VulkanError(VK_ERROR_OUT_OF_DEVICE_MEMORY,
                      fmt::format("vkAllocateMemory for a {}-item chunk failed: VK_ERROR_OUT_OF_DEVICE_MEMORY "
                                  "[an injected fault: DeviceFaults::out_of_memory_above_items = {}]",
                                  n, *oom_items_));
  ensure(kItems, sizeof(ItemGpu) * n);
  ensure(kInstances, sizeof(PartInstance) * n * P);
  ensure(kFootprints, sizeof(Footprint) * n * P);
  ensure(kSurface, kSurfaceBytesPerPixel * pixels);   // the depth test needs depth even when it is not returned
  if (plan.hist_words) ensure(kHistograms, sizeof(std::uint32_t) * n * plan.hist_words);
  ensure(kResults, sizeof(std::uint32_t) * n * plan.result_stride);
  update_descriptors();

  ItemGpu* item = buffers_[kItems]->data<ItemGpu>();
  std::uint32_t label_base = 0;
  item_label_base_.resize(n);
  for (std::size_t i = begin; i < end; ++i, ++item) {
    item_label_base_[i - begin] = label_base;
    const Roi& roi = prepared_.rois[i];
    *item = {roi.x0, roi.y0, roi.x1, roi.y1, static_cast<std::uint32_t>(i % V), static_cast<std::uint32_t>((i - begin) * P),
             label_base, 0};
    label_base += static_cast<std::uint32_t>(roi.area());
  }
  std::memcpy(buffers_[kInstances]->mapped, prepared_.instances.data() + begin * P, sizeof(PartInstance) * n * P);
  std::memcpy(buffers_[kFootprints]->mapped, prepared_.footprints.data() + begin * P, sizeof(Footprint) * n * P);

  // Device buffers the host must read but cannot map go through one staging buffer.
  const bool want_labels = plan.host_reduce || request.outputs.labels || request.outputs.depth;
  struct Readback { std::uint32_t binding; VkDeviceSize bytes; VkDeviceSize staging_offset; };
  std::vector<Readback> readbacks;
  VkDeviceSize staging_bytes = 0;
  auto need = [&](std::uint32_t b, VkDeviceSize bytes) {
    if (buffers_[b]->mapped == nullptr) {
      readbacks.push_back({b, bytes, staging_bytes});
      staging_bytes += bytes;
    }
  };
  if (want_labels) need(kSurface, kSurfaceBytesPerPixel * pixels);
  if (plan.flags & kFlagKeepHistograms) need(kHistograms, sizeof(std::uint32_t) * n * plan.hist_words);
  if (staging_bytes && (!staging_ || staging_->size < staging_bytes))
    staging_ = context_->create_buffer(staging_bytes, MemoryUse::Readback);

  const bool clear_hist = plan.hist_words && ((plan.flags & kFlagKeepHistograms) || histograms_dirty_);
  const VkDeviceSize hist_bytes = clear_hist ? sizeof(std::uint32_t) * n * plan.hist_words : 0;
  RenderKernelParams params{static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(P),
                            static_cast<std::uint32_t>(G), plan.flags, plan.result_stride, {0, 0, 0}};
  std::vector<std::shared_ptr<const Buffer>> keep(buffers_.begin(), buffers_.end());
  if (staging_bytes) keep.push_back(staging_);
  result.stages.upload_ms += ms_since(t0);

  // Host reduction of a mapped scratch leaves it zeroed; anything else leaves labels in it.
  const bool rezero = plan.host_reduce && buffers_[kSurface]->mapped != nullptr;
  const std::size_t zero_pixels = rezero ? surface_zero_pixels_ : 0;
  surface_zero_pixels_ = 0;   // until the host has re-zeroed it (an exception leaves it unknown)

  t0 = Clock::now();
  Submission submission = context_->submit(std::move(keep), [&](VkCommandBuffer cmd) {
    // The (label, depth) scratch starts at zero: background at the largest depth (kDepthKey).
    // (Reducing on the host re-zeroes what it has read, so only a grown part needs the fill.)
    if (pixels > zero_pixels)
      vkCmdFillBuffer(cmd, buffers_[kSurface]->buffer.get(), kSurfaceBytesPerPixel * zero_pixels,
                      kSurfaceBytesPerPixel * (pixels - zero_pixels), 0);
    // The histogram scratch must start at zero: after an allocation, after a call that
    // returned histograms (the kernel then leaves counts in place), and for every chunk of such a call.
    if (clear_hist) vkCmdFillBuffer(cmd, buffers_[kHistograms]->buffer.get(), 0, hist_bytes, 0);
    VkMemoryBarrier fill{VK_STRUCTURE_TYPE_MEMORY_BARRIER, nullptr, VK_ACCESS_TRANSFER_WRITE_BIT,
                         VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT};
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &fill, 0,
                         nullptr, 0, nullptr);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipe);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_layout_.get(), 0, 1, &set_, 0, nullptr);
    vkCmdPushConstants(cmd, pipeline_layout_.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
    vkCmdDispatch(cmd, static_cast<std::uint32_t>(n), 1, 1);
    VkMemoryBarrier done{VK_STRUCTURE_TYPE_MEMORY_BARRIER, nullptr, VK_ACCESS_SHADER_WRITE_BIT,
                         VK_ACCESS_HOST_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT};
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &done, 0, nullptr, 0,
                         nullptr);
    for (const Readback& r : readbacks) {
      VkBufferCopy copy{0, r.staging_offset, r.bytes};
      vkCmdCopyBuffer(cmd, buffers_[r.binding]->buffer.get(), staging_->buffer.get(), 1, &copy);
    }
    if (!readbacks.empty()) {
      VkMemoryBarrier copied{VK_STRUCTURE_TYPE_MEMORY_BARRIER, nullptr, VK_ACCESS_TRANSFER_WRITE_BIT,
                             VK_ACCESS_HOST_READ_BIT};
      vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &copied, 0,
                           nullptr, 0, nullptr);
    }
  });
  submission.wait();
  if (plan.hist_words) histograms_dirty_ = (plan.flags & kFlagKeepHistograms) != 0;
  result.stages.render_ms += ms_since(t0);

  t0 = Clock::now();
  auto host_view = [&](std::uint32_t b) -> const std::uint8_t* {
    if (buffers_[b]->mapped) return static_cast<const std::uint8_t*>(buffers_[b]->mapped);
    for (const Readback& r : readbacks)
      if (r.binding == b) return static_cast<const std::uint8_t*>(staging_->mapped) + r.staging_offset;
    return nullptr;
  };
  if (plan.host_reduce) {
    reduce_chunk_on_host(request, begin, end, reinterpret_cast<const std::uint32_t*>(host_view(kSurface)),
                         rezero ? buffers_[kSurface]->data<std::uint32_t>() : nullptr, result);
    if (rezero) surface_zero_pixels_ = std::max(zero_pixels, pixels);
    result.stages.reduce_ms += ms_since(t0);
    return;
  }
  const std::uint32_t* res = buffers_[kResults]->data<std::uint32_t>();
  for (std::size_t i = begin; i < end; ++i, res += plan.result_stride) {
    auto wide = [&](int k) { return std::uint64_t{res[2 + k]} | std::uint64_t{res[5 + k]} << 32; };
    result.silhouettes[i] = {res[0], res[1], wide(0), wide(1), wide(2)};
    for (int g = 0; g < G; ++g) {
      result.group_pixels[i * G + g] = res[kResultHeader + g];
      result.bhattacharyya[i * G + g] = render_detail::bhattacharyya_from_fixed(res[kResultHeader + G + g]);
    }
  }
  if (plan.flags & kFlagKeepHistograms)
    std::memcpy(result.histograms.data() + begin * plan.hist_words, host_view(kHistograms),
                sizeof(std::uint32_t) * n * plan.hist_words);
  if (want_labels) {
    // (label, depth bits) pairs; depth output needs the label too: background → 0.
    const auto* surface = reinterpret_cast<const std::uint32_t*>(host_view(kSurface));
    std::size_t base = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const Roi& roi = prepared_.rois[i];
      const int width = prepared_.view(static_cast<int>(i % V)).width;
      for (int y = roi.y0; y < roi.y1; ++y) {
        const std::size_t dst = result.image_offsets[i] + static_cast<std::size_t>(y) * width + roi.x0;
        const std::size_t src = base + static_cast<std::size_t>(y - roi.y0) * roi.width();
        for (int x = 0; x < roi.width(); ++x) {
          const std::uint32_t label = surface[2 * (src + x)];
          if (request.outputs.labels) result.labels[dst + x] = label;
          if (request.outputs.depth && label != 0)
            result.depth[dst + x] = std::bit_cast<float>(surface[2 * (src + x) + 1] ^ kDepthKey);
        }
      }
      base += roi.area();
    }
  }
  result.stages.download_ms += ms_since(t0);
}

// reduce_item (the CPU backends' reduction) per item, in parallel, from each item's ROI of the
// (label, depth bits) scratch; a non-null `rezero` (the same scratch, mapped) is then cleared
// item by item while still in cache, which spares the next chunk's fill.
void VulkanRenderer::reduce_chunk_on_host(const BatchRequest& request, std::size_t begin, std::size_t end,
                                          const std::uint32_t* surface, std::uint32_t* rezero, BatchResult& result) {
  const int V = prepared_.views;
  const bool want_depth = request.outputs.depth;
  arena_.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 4), [&](const tbb::blocked_range<std::size_t>& r) {
      HostScratch& s = host_scratch_.local();
      s.reduction.reserve(reduction_plan_.groups);
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const Roi& roi = prepared_.rois[i];
        const std::size_t area = roi.area();
        const std::size_t base = 2 * std::size_t{item_label_base_[i - begin]};
        const std::uint32_t* src = surface + base;
        if (s.labels.size() < area) s.labels.resize(area);
        split_labels(src, area, s.labels.data());
        if (want_depth) {
          if (s.depth.size() < area) s.depth.resize(area);
          for (std::size_t k = 0; k < area; ++k)
            s.depth[k] = src[2 * k] != 0 ? std::bit_cast<float>(src[2 * k + 1] ^ kDepthKey) : 0.0f;
        }
        if (rezero) std::memset(rezero + base, 0, kSurfaceBytesPerPixel * area);
        render_detail::reduce_item(reduction_plan_, static_cast<int>(i) / V, static_cast<int>(i) % V, roi, s.labels.data(),
                                   s.depth.data(), s.reduction, result);
      }
    });
  });
}

}  // namespace
}  // namespace vk

std::unique_ptr<Renderer> make_vulkan_renderer(const RendererOptions& options) {
  return make_vulkan_renderer(options, VulkanOptions{});
}

std::unique_ptr<Renderer> make_vulkan_renderer(const RendererOptions& options, const VulkanOptions& vulkan) {
  if (vulkan.min_workgroup != 0 && (!std::has_single_bit(vulkan.min_workgroup) || vulkan.min_workgroup < vk::kMinWorkgroup ||
                                    vulkan.min_workgroup > 1024))
    throw Error(fmt::format("VulkanOptions.min_workgroup is {}: it must be 0 or a power of two from {} to 1024",
                            vulkan.min_workgroup, vk::kMinWorkgroup));
  VulkanOptions resolved = vulkan;
  if (const char* env = std::getenv("HYPOTRACK_VULKAN_REDUCE");
      env != nullptr && resolved.reductions == VulkanOptions::Reductions::Automatic) {
    if (std::strcmp(env, "kernel") == 0)
      resolved.reductions = VulkanOptions::Reductions::Kernel;
    else if (std::strcmp(env, "host") == 0)
      resolved.reductions = VulkanOptions::Reductions::Host;
    else
      throw Error(fmt::format("HYPOTRACK_VULKAN_REDUCE is '{}': it must be 'kernel' or 'host'", env));
  }
  RendererOptions embree = options;
  embree.backend = "embree";
  return std::make_unique<FallbackRenderer>(
      RendererFactory{"Vulkan", [options, resolved] { return std::make_unique<vk::VulkanRenderer>(options, resolved); }},
      RendererFactory{"Embree", [embree] { return make_renderer(embree); }});
}

std::optional<VulkanKernelInfo> vulkan_kernel_info(const Renderer& renderer) {
  const Renderer* primary = &renderer;
  if (const auto* fallback = dynamic_cast<const FallbackRenderer*>(&renderer)) primary = fallback->primary();
  if (const auto* vulkan = dynamic_cast<const vk::VulkanRenderer*>(primary)) return vulkan->kernel_info();
  return std::nullopt;
}

VulkanSurvey survey_vulkan_devices(const std::string& preference) {
  VulkanSurvey survey;
  try {
    for (const vk::DeviceReport& r : vk::survey_devices({preference, false, {}}))
      survey.devices.push_back({r.index, r.name, r.type, r.api_version, r.driver, r.chosen, r.reason,
                                static_cast<std::size_t>(r.max_storage_buffer_range), r.max_shared_memory,
                                r.max_workgroup_count_x});
    survey.available = true;
  } catch (const Error& e) {
    survey.error = e.what();
  }
  return survey;
}

}  // namespace hypotrack
