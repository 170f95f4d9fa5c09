// Kernels: module, layout, pipeline, descriptor set cache.
#include "raster/vulkan/kernel.h"

#include <algorithm>
#include <cxxabi.h>
#include <cstdlib>
#include <functional>
#include <cstring>
#include <map>

#include <hierslam/error.h>

#include "raster/vulkan/shaders.h"

namespace hierslam::vk {
namespace {

constexpr uint32_t kSetsPerPool = 32;
constexpr size_t kMaxCachedSets = 256;

// What the pipeline layout needs from the SPIR-V: the number of bindings (OpDecorate Binding)
// and the local size (OpExecutionMode LocalSize).
void reflect(const SpirvBlob& b, uint32_t& bindings, uint32_t local[3]) {
  constexpr uint32_t kOpExecutionMode = 16, kOpDecorate = 71, kDecorationBinding = 33,
                     kExecutionModeLocalSize = 17;
  bindings = 0;
  for (size_t i = 5; i < b.count;) {
    const uint32_t word = b.words[i];
    const uint32_t op = word & 0xffff, len = word >> 16;
    if (len == 0 || i + len > b.count) break;
    if (op == kOpDecorate && len >= 4 && b.words[i + 2] == kDecorationBinding)
      bindings = std::max(bindings, b.words[i + 3] + 1);
    if (op == kOpExecutionMode && len >= 6 && b.words[i + 2] == kExecutionModeLocalSize)
      for (int k = 0; k < 3; ++k) local[k] = b.words[i + 3 + k];
    i += len;
  }
}

// The push block's members (offset, size) from the SPIR-V: the struct behind the variable of
// storage class PushConstant, its members' Offset decorations, and each member type's size
// (scalars, vectors, matrices by their MatrixStride, arrays by their ArrayStride, structs up to
// their last member's end).
std::vector<PushMember> reflect_push_block(const SpirvBlob& b) {
  enum : uint32_t {
    kOpTypeInt = 21, kOpTypeFloat = 22, kOpTypeVector = 23, kOpTypeMatrix = 24, kOpTypeArray = 28,
    kOpTypeStruct = 30, kOpTypePointer = 32, kOpConstant = 43, kOpVariable = 59, kOpDecorate = 71,
    kOpMemberDecorate = 72, kDecorationArrayStride = 6, kDecorationMatrixStride = 7, kDecorationOffset = 35,
    kStoragePushConstant = 9
  };
  std::map<uint32_t, std::vector<uint32_t>> types;  // id -> the instruction's words after the id
  std::map<uint32_t, uint32_t> constants, array_stride, pointee;
  std::map<uint32_t, std::map<uint32_t, uint32_t>> member_offset, member_matrix_stride;
  uint32_t block_pointer = 0;
  for (size_t i = 5; i < b.count;) {
    const uint32_t op = b.words[i] & 0xffff, len = b.words[i] >> 16;
    if (len == 0 || i + len > b.count) break;
    const uint32_t* w = b.words + i;
    switch (op) {
      case kOpTypeInt: case kOpTypeFloat: case kOpTypeVector: case kOpTypeMatrix:
      case kOpTypeArray: case kOpTypeStruct:
        types[w[1]] = {op};
        types[w[1]].insert(types[w[1]].end(), w + 2, w + len);
        break;
      case kOpTypePointer:
        if (len >= 4) pointee[w[1]] = w[3];
        break;
      case kOpConstant:
        if (len >= 4) constants[w[2]] = w[3];
        break;
      case kOpVariable:
        if (len >= 4 && w[3] == kStoragePushConstant) block_pointer = w[1];
        break;
      case kOpDecorate:
        if (len >= 4 && w[2] == kDecorationArrayStride) array_stride[w[1]] = w[3];
        break;
      case kOpMemberDecorate:
        if (len >= 5 && w[3] == kDecorationOffset) member_offset[w[1]][w[2]] = w[4];
        if (len >= 5 && w[3] == kDecorationMatrixStride) member_matrix_stride[w[1]][w[2]] = w[4];
        break;
      default:
        break;
    }
    i += len;
  }
  if (!block_pointer || !pointee.count(block_pointer)) return {};
  // Size of type `id`; `matrix_stride` is that of the member holding it (0: none given).
  std::function<uint32_t(uint32_t, uint32_t)> size_of = [&](uint32_t id, uint32_t matrix_stride) -> uint32_t {
    const auto t = types.find(id);
    if (t == types.end()) return 0;
    const std::vector<uint32_t>& d = t->second;
    switch (d[0]) {
      case kOpTypeInt: case kOpTypeFloat: return d[1] / 8;
      case kOpTypeVector: return d[2] * size_of(d[1], 0);
      case kOpTypeMatrix: return d[2] * (matrix_stride ? matrix_stride : size_of(d[1], 0));
      case kOpTypeArray: {
        const uint32_t stride = array_stride.count(id) ? array_stride[id] : size_of(d[1], matrix_stride);
        return stride * (constants.count(d[2]) ? constants[d[2]] : 0);
      }
      case kOpTypeStruct: {
        uint32_t end = 0;
        for (uint32_t m = 0; m + 1 < d.size(); ++m)
          end = std::max(end, member_offset[id][m] + size_of(d[m + 1], member_matrix_stride[id][m]));
        return end;
      }
    }
    return 0;
  };
  const uint32_t block = pointee[block_pointer];
  const auto t = types.find(block);
  if (t == types.end() || t->second[0] != kOpTypeStruct) return {};
  std::vector<PushMember> members;
  for (uint32_t m = 0; m + 1 < t->second.size(); ++m)
    members.push_back({member_offset[block][m], size_of(t->second[m + 1], member_matrix_stride[block][m])});
  return members;
}

// The name of each storage buffer binding's array (set 0, binding i: the one member of its block,
// `float final_T[]` -> "final_T"), from OpMemberName; "" where the SPIR-V carries no name.
std::vector<std::string> reflect_binding_names(const SpirvBlob& b) {
  enum : uint32_t { kOpMemberName = 6, kOpTypePointer = 32, kOpVariable = 59, kOpDecorate = 71, kDecorationBinding = 33 };
  std::map<uint32_t, std::string> first_member;  // struct id -> member 0's name
  std::map<uint32_t, uint32_t> pointee, variable_type, binding_of;
  for (size_t i = 5; i < b.count;) {
    const uint32_t op = b.words[i] & 0xffff, len = b.words[i] >> 16;
    if (len == 0 || i + len > b.count) break;
    const uint32_t* w = b.words + i;
    if (op == kOpMemberName && len >= 4 && w[2] == 0)
      first_member[w[1]] = std::string(reinterpret_cast<const char*>(w + 3), strnlen(reinterpret_cast<const char*>(w + 3), 4 * (len - 3)));
    if (op == kOpTypePointer && len >= 4) pointee[w[1]] = w[3];
    if (op == kOpVariable && len >= 4) variable_type[w[2]] = w[1];
    if (op == kOpDecorate && len >= 4 && w[2] == kDecorationBinding) binding_of[w[1]] = w[3];
    i += len;
  }
  std::vector<std::string> names;
  for (const auto& [variable, binding] : binding_of) {
    if (names.size() <= binding) names.resize(binding + 1);
    const auto type = variable_type.find(variable);
    if (type == variable_type.end() || !pointee.count(type->second)) continue;
    const auto member = first_member.find(pointee[type->second]);
    if (member != first_member.end()) names[binding] = member->second;
  }
  return names;
}

std::string describe(const PushMember& m) {
  return "offset " + std::to_string(m.offset) + ", " + std::to_string(m.size) + " bytes";
}

}  // namespace

Kernel::Kernel(std::shared_ptr<Context> ctx, const std::string& name, int bindings)
    : ctx_(std::move(ctx)), name_(name) {
  const SpirvBlob& blob = find_spirv(name);
  uint32_t reflected = 0;
  reflect(blob, reflected, local_size_);
  push_block_ = reflect_push_block(blob);
  bindings_ = bindings >= 0 ? uint32_t(bindings) : reflected;
  binding_names_ = reflect_binding_names(blob);
  binding_names_.resize(bindings_);
  VkDevice dev = ctx_->device();

  VkShaderModuleCreateInfo mci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  mci.codeSize = blob.count * 4;
  mci.pCode = blob.words;
  check(vkCreateShaderModule(dev, &mci, nullptr, &module_), ("vkCreateShaderModule(" + name + ")").c_str());

  std::vector<VkDescriptorSetLayoutBinding> lb(bindings_);
  for (uint32_t i = 0; i < bindings_; ++i) {
    lb[i].binding = i;
    lb[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    lb[i].descriptorCount = 1;
    lb[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  VkDescriptorSetLayoutCreateInfo lci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  lci.bindingCount = bindings_;
  lci.pBindings = lb.data();
  check(vkCreateDescriptorSetLayout(dev, &lci, nullptr, &set_layout_), "vkCreateDescriptorSetLayout");

  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, kMaxPushBytes};
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 1;
  pli.pSetLayouts = &set_layout_;
  pli.pushConstantRangeCount = 1;
  pli.pPushConstantRanges = &range;
  check(vkCreatePipelineLayout(dev, &pli, nullptr, &layout_), "vkCreatePipelineLayout");

  VkComputePipelineCreateInfo cpi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  cpi.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  cpi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  cpi.stage.module = module_;
  cpi.stage.pName = "main";
  cpi.layout = layout_;
  check(vkCreateComputePipelines(dev, VK_NULL_HANDLE, 1, &cpi, nullptr, &pipeline_),
        ("vkCreateComputePipelines(" + name + ")").c_str());
}

Kernel::~Kernel() {
  VkDevice dev = ctx_->device();
  auto pools = pools_;
  auto pipeline = pipeline_;
  auto layout = layout_;
  auto set_layout = set_layout_;
  auto module = module_;
  ctx_->defer([dev, pools, pipeline, layout, set_layout, module] {
    for (VkDescriptorPool p : pools) vkDestroyDescriptorPool(dev, p, nullptr);
    vkDestroyPipeline(dev, pipeline, nullptr);
    vkDestroyPipelineLayout(dev, layout, nullptr);
    vkDestroyDescriptorSetLayout(dev, set_layout, nullptr);
    vkDestroyShaderModule(dev, module, nullptr);
  });
}

void Kernel::check_push(const PushLayout& layout) {
  if (&layout == checked_push_) return;
  const auto fail = [&](const std::string& what) {
    throw Error("vulkan: kernel '" + name_ + "': push constants " + layout.name + " do not match the shader's push block: " + what);
  };
  if (layout.members.size() != push_block_.size())
    fail(std::to_string(layout.members.size()) + " members on the host, " + std::to_string(push_block_.size()) +
         " in the shader");
  for (size_t m = 0; m < push_block_.size(); ++m)
    if (!(layout.members[m] == push_block_[m]))
      fail("member " + std::to_string(m) + " at " + describe(layout.members[m]) + " on the host, " +
           describe(push_block_[m]) + " in the shader");
  if (layout.size > kMaxPushBytes) fail(std::to_string(layout.size) + " bytes, more than " + std::to_string(kMaxPushBytes));
  checked_push_ = &layout;
}

std::string type_name(const char* mangled) {
  int status = 0;
  char* readable = abi::__cxa_demangle(mangled, nullptr, nullptr, &status);
  std::string name = status == 0 && readable ? readable : mangled;
  std::free(readable);
  const size_t colon = name.rfind("::");
  return colon == std::string::npos ? name : name.substr(colon + 2);
}

void Kernel::new_pool() {
  VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, std::max(1u, bindings_) * kSetsPerPool};
  VkDescriptorPoolCreateInfo pci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pci.maxSets = kSetsPerPool;
  pci.poolSizeCount = 1;
  pci.pPoolSizes = &size;
  VkDescriptorPool pool;
  check(vkCreateDescriptorPool(ctx_->device(), &pci, nullptr, &pool), "vkCreateDescriptorPool");
  pools_.push_back(pool);
  pool_index_ = pools_.size() - 1;
  sets_in_pool_ = 0;
}

VkDescriptorSet Kernel::descriptor_set(const std::vector<const Buffer*>& buffers) {
  if (buffers.size() != bindings_)
    throw Error("vulkan: kernel '" + name_ + "' has " + std::to_string(bindings_) + " bindings, " +
                std::to_string(buffers.size()) + " buffers given");
  std::vector<uint64_t> key(buffers.size());
  for (size_t i = 0; i < buffers.size(); ++i) {
    if (!buffers[i] || !buffers[i]->handle())
      throw Error("vulkan: kernel '" + name_ + "': binding " + std::to_string(i) +
                  (buffers[i] ? " ('" + buffers[i]->name() + "')" : std::string()) + " has no storage (call ensure())");
    key[i] = buffers[i]->generation();
  }
  for (const CachedSet& c : cache_)
    if (c.key == key) return c.set;

  // Sets of buffers that no longer exist pile up: drop them all when no batch uses them.
  if (cache_.size() >= kMaxCachedSets && ctx_->open_batches() == 0) {
    cache_.clear();
    for (VkDescriptorPool p : pools_) vkResetDescriptorPool(ctx_->device(), p, 0);
    pool_index_ = 0;
    sets_in_pool_ = 0;
  }
  if (pools_.empty() || sets_in_pool_ == kSetsPerPool) {
    if (!pools_.empty() && pool_index_ + 1 < pools_.size()) {
      ++pool_index_;  // a pool emptied by the last reset
      sets_in_pool_ = 0;
    } else {
      new_pool();
    }
  }
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pools_[pool_index_];
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &set_layout_;
  VkDescriptorSet set;
  check(vkAllocateDescriptorSets(ctx_->device(), &ai, &set), "vkAllocateDescriptorSets");
  ++sets_in_pool_;

  std::vector<VkDescriptorBufferInfo> infos(buffers.size());
  std::vector<VkWriteDescriptorSet> writes(buffers.size());
  for (size_t i = 0; i < buffers.size(); ++i) {
    // A buffer grown by doubling may pass the device's storage buffer range while its used
    // part does not (users check what they need: ForwardPass::run).
    const uint64_t range = std::min<uint64_t>(buffers[i]->size(), ctx_->info().max_storage_buffer_range);
    infos[i] = {buffers[i]->handle(), 0, range};
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = uint32_t(i);
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(ctx_->device(), uint32_t(writes.size()), writes.data(), 0, nullptr);
  cache_.push_back({std::move(key), set});
  return set;
}

void Kernel::check_bindings(const Binding* bindings, size_t count) const {
  if (count != bindings_)
    throw Error("vulkan: kernel '" + name_ + "' has " + std::to_string(bindings_) + " bindings, " +
                std::to_string(count) + " buffers given");
  for (size_t i = 0; i < count; ++i) {
    const std::string& declared = binding_names_[i];
    if (!declared.empty() && declared != bindings[i].name)
      throw Error("vulkan: kernel '" + name_ + "': binding " + std::to_string(i) + " is '" + declared +
                  "' in the shader, the host binds '" + bindings[i].name + "'" +
                  (bindings[i].buffer ? " (buffer '" + bindings[i].buffer->name() + "')" : std::string()));
  }
}

}  // namespace hierslam::vk
