#include <fmt/core.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>

#include "gpu/context_impl.hpp"
#include "gpu/vk_check.hpp"

namespace hulltrack {
namespace gpu {

GpuError::GpuError(VkResult result, const std::string& what)
    : Error(what + " failed: " + resultName(result)), result_(result) {}

const char* resultName(VkResult r) {
  switch (r) {
#define HT_CASE(x) \
  case x:          \
    return #x;
    HT_CASE(VK_SUCCESS)
    HT_CASE(VK_NOT_READY)
    HT_CASE(VK_TIMEOUT)
    HT_CASE(VK_INCOMPLETE)
    HT_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    HT_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    HT_CASE(VK_ERROR_INITIALIZATION_FAILED)
    HT_CASE(VK_ERROR_DEVICE_LOST)
    HT_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    HT_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    HT_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    HT_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    HT_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    HT_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    HT_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    HT_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef HT_CASE
    default:
      return "VkResult error";
  }
}

}  // namespace gpu

namespace {

std::mutex g_handler_mutex;
std::function<void(const std::string&)> g_handler = [](const std::string& m) {
  fmt::print(stderr, "vulkan validation: {}\n", m);
};

VKAPI_ATTR VkBool32 VKAPI_CALL onValidationMessage(
    VkDebugUtilsMessageSeverityFlagBitsEXT, VkDebugUtilsMessageTypeFlagsEXT,
    const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* impl = static_cast<GpuContext::Impl*>(user);
  ++impl->validation_messages;
  std::lock_guard lock(g_handler_mutex);
  if (g_handler) g_handler(data && data->pMessage ? data->pMessage : "(no message)");
  return VK_FALSE;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

const char* typeName(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

// discrete > integrated > virtual > CPU (the order of preference).
int typeRank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

GpuDeviceInfo describe(VkPhysicalDevice pd, uint32_t index) {
  VkPhysicalDeviceProperties p;
  vkGetPhysicalDeviceProperties(pd, &p);
  return {index, p.deviceName, typeName(p.deviceType),
          fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(p.apiVersion),
                      VK_API_VERSION_MINOR(p.apiVersion), VK_API_VERSION_PATCH(p.apiVersion))};
}

constexpr const char* kNoVulkan =
    "no Vulkan device found: install mesa-vulkan-drivers (it provides lavapipe, the "
    "software device) or a GPU driver";

bool hasLayer(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

VkInstance createInstance(bool validation, GpuContext::Impl* impl) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "hulltrack";
  app.pEngineName = "hulltrack";
  app.apiVersion = VK_API_VERSION_1_1;
  VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  info.pApplicationInfo = &app;
  const char* layer = "VK_LAYER_KHRONOS_validation";
  const char* extension = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
  VkDebugUtilsMessengerCreateInfoEXT messenger{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  if (validation) {
    if (!hasLayer(layer))
      throw Error("the Vulkan validation layer was requested but is not installed "
                  "(install vulkan-validationlayers)");
    info.enabledLayerCount = 1;
    info.ppEnabledLayerNames = &layer;
    info.enabledExtensionCount = 1;
    info.ppEnabledExtensionNames = &extension;
    messenger.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                                VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messenger.pfnUserCallback = onValidationMessage;
    messenger.pUserData = impl;
    info.pNext = &messenger;  // also reports problems in instance creation itself
  }
  VkInstance instance = VK_NULL_HANDLE;
  const VkResult r = vkCreateInstance(&info, nullptr, &instance);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER) throw Error(kNoVulkan);
  gpu::vkCheck(r, "vkCreateInstance");
  if (validation && impl) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT"));
    if (!create || create(instance, &messenger, nullptr, &impl->messenger) != VK_SUCCESS) {
      vkDestroyInstance(instance, nullptr);
      throw Error("cannot install the Vulkan validation message callback");
    }
  }
  return instance;
}

std::vector<VkPhysicalDevice> physicalDevices(VkInstance instance) {
  uint32_t n = 0;
  HT_VK(vkEnumeratePhysicalDevices(instance, &n, nullptr));
  std::vector<VkPhysicalDevice> devices(n);
  HT_VK(vkEnumeratePhysicalDevices(instance, &n, devices.data()));
  devices.resize(n);
  return devices;
}

std::optional<uint32_t> computeQueueFamily(VkPhysicalDevice pd) {
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
  std::vector<VkQueueFamilyProperties> families(n);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, families.data());
  for (uint32_t i = 0; i < n; ++i)
    if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return i;
  return std::nullopt;
}

std::string deviceList(const std::vector<VkPhysicalDevice>& devices) {
  std::string s;
  for (uint32_t i = 0; i < devices.size(); ++i) {
    const GpuDeviceInfo d = describe(devices[i], i);
    s += fmt::format("\n  [{}] {} ({})", i, d.name, d.type);
  }
  return s;
}

uint32_t chooseDevice(const std::vector<VkPhysicalDevice>& devices, const std::string& wanted) {
  if (!wanted.empty()) {
    const bool numeric = std::all_of(wanted.begin(), wanted.end(), ::isdigit);
    if (numeric) {
      const unsigned long index = std::stoul(wanted);
      if (index < devices.size()) return uint32_t(index);
    } else {
      for (uint32_t i = 0; i < devices.size(); ++i)
        if (lower(describe(devices[i], i).name).find(lower(wanted)) != std::string::npos &&
            computeQueueFamily(devices[i]))
          return i;
    }
    throw Error("no Vulkan device matches '" + wanted + "'; available:" + deviceList(devices));
  }
  int best = -1, best_rank = -1;
  for (uint32_t i = 0; i < devices.size(); ++i) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(devices[i], &p);
    if (computeQueueFamily(devices[i]) && typeRank(p.deviceType) > best_rank) {
      best = int(i);
      best_rank = typeRank(p.deviceType);
    }
  }
  if (best < 0) throw Error("no Vulkan device with a compute queue; available:" + deviceList(devices));
  return uint32_t(best);
}

bool envFlag(const char* name) {
  const char* v = std::getenv(name);
  return v && v[0] && std::strcmp(v, "0") != 0;
}

void fillDeviceFacts(GpuContext::Impl& impl, uint32_t index) {
  vkGetPhysicalDeviceProperties(impl.physical, &impl.properties);
  vkGetPhysicalDeviceMemoryProperties(impl.physical, &impl.memory);
  impl.info = describe(impl.physical, index);
}

}  // namespace

void setValidationHandler(std::function<void(const std::string&)> handler) {
  std::lock_guard lock(g_handler_mutex);
  g_handler = std::move(handler);
}

std::vector<GpuDeviceInfo> listGpuDevices() {
  VkInstance instance = createInstance(false, nullptr);
  std::vector<GpuDeviceInfo> out;
  try {
    const auto devices = physicalDevices(instance);
    for (uint32_t i = 0; i < devices.size(); ++i) out.push_back(describe(devices[i], i));
  } catch (...) {
    vkDestroyInstance(instance, nullptr);
    throw;
  }
  vkDestroyInstance(instance, nullptr);
  if (out.empty()) throw Error(kNoVulkan);
  return out;
}

GpuContext::Impl::~Impl() {
  if (!owns) return;  // an adopted device belongs to the host application
  if (device) {
    vkDeviceWaitIdle(device);
    vkDestroyDevice(device, nullptr);
  }
  if (messenger) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance, messenger, nullptr);
  }
  if (instance) vkDestroyInstance(instance, nullptr);
}

uint32_t GpuContext::Impl::memoryType(uint32_t type_bits, VkMemoryPropertyFlags required,
                                      VkMemoryPropertyFlags preferred) const {
  int fallback = -1;
  for (uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    if (!(type_bits & (1u << i))) continue;
    const VkMemoryPropertyFlags f = memory.memoryTypes[i].propertyFlags;
    if ((f & required) != required) continue;
    if ((f & preferred) == preferred) return i;
    if (fallback < 0) fallback = int(i);
  }
  if (fallback < 0) throw Error("no Vulkan memory type with the required properties");
  return uint32_t(fallback);
}

GpuContext::GpuContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpuContext::~GpuContext() = default;

std::shared_ptr<GpuContext> GpuContext::create(const GpuOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->owns = true;
  const bool validation = options.validation || envFlag("HULLTRACK_VALIDATION");
  impl->instance = createInstance(validation, impl.get());
  const auto devices = physicalDevices(impl->instance);
  if (devices.empty()) throw Error(kNoVulkan);
  std::string wanted = options.device;
  if (wanted.empty())
    if (const char* env = std::getenv("HULLTRACK_DEVICE")) wanted = env;
  const uint32_t index = chooseDevice(devices, wanted);
  impl->physical = devices[index];
  impl->queue_family = *computeQueueFamily(impl->physical);
  fillDeviceFacts(*impl, index);

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue.queueFamilyIndex = impl->queue_family;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;
  VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue;
  HT_VK(vkCreateDevice(impl->physical, &info, nullptr, &impl->device));
  vkGetDeviceQueue(impl->device, impl->queue_family, 0, &impl->queue);
  return std::shared_ptr<GpuContext>(new GpuContext(std::move(impl)));
}

std::shared_ptr<GpuContext> GpuContext::adopt(const HostVulkanDevice& host) {
  if (!host.instance || !host.physical_device || !host.device || !host.queue)
    throw Error("GpuContext::adopt: instance, physical_device, device and queue must all be set");
  auto impl = std::make_unique<Impl>();
  impl->owns = false;
  impl->instance = host.instance;
  impl->physical = host.physical_device;
  impl->device = host.device;
  impl->queue = host.queue;
  impl->queue_family = host.queue_family_index;
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(host.physical_device, &n, nullptr);
  std::vector<VkQueueFamilyProperties> families(n);
  vkGetPhysicalDeviceQueueFamilyProperties(host.physical_device, &n, families.data());
  if (host.queue_family_index >= n ||
      !(families[host.queue_family_index].queueFlags & VK_QUEUE_COMPUTE_BIT))
    throw Error("GpuContext::adopt: queue family " + std::to_string(host.queue_family_index) +
                " does not support compute");
  uint32_t index = 0;
  const auto devices = physicalDevices(host.instance);
  for (uint32_t i = 0; i < devices.size(); ++i)
    if (devices[i] == host.physical_device) index = i;
  fillDeviceFacts(*impl, index);
  return std::shared_ptr<GpuContext>(new GpuContext(std::move(impl)));
}

const GpuDeviceInfo& GpuContext::device() const { return impl_->info; }
bool GpuContext::ownsDevice() const { return impl_->owns; }
std::size_t GpuContext::validationMessages() const { return impl_->validation_messages; }
void GpuContext::waitIdle() const { HT_VK(vkQueueWaitIdle(impl_->queue)); }

}  // namespace hulltrack
