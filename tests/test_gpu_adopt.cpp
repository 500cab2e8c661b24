// Embedding: a host application creates its own Vulkan instance and device, hands them
// to hulltrack, runs work, and keeps using (then destroys) its handles afterwards.
#include <gtest/gtest.h>
#include <vulkan/vulkan.h>

#include <opencv2/imgproc.hpp>

#include "hulltrack/error.hpp"
#include "hulltrack/gpu.hpp"
#include "hulltrack/hull.hpp"
#include "sensor/carve_gpu.hpp"

namespace hulltrack {
namespace {

VKAPI_ATTR VkBool32 VKAPI_CALL hostMessenger(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                             VkDebugUtilsMessageTypeFlagsEXT,
                                             const VkDebugUtilsMessengerCallbackDataEXT* data,
                                             void* user) {
  static_cast<std::vector<std::string>*>(user)->push_back(data->pMessage);
  return VK_FALSE;
}

// What a host application owns: created here, destroyed by the test, never by hulltrack.
struct HostApplication {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t family = 0;
  std::vector<std::string> messages;

  HostApplication() {
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.apiVersion = VK_API_VERSION_1_1;
    const char* layer = "VK_LAYER_KHRONOS_validation";
    const char* ext = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
    VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    info.pApplicationInfo = &app;
    info.enabledLayerCount = 1;
    info.ppEnabledLayerNames = &layer;
    info.enabledExtensionCount = 1;
    info.ppEnabledExtensionNames = &ext;
    EXPECT_EQ(vkCreateInstance(&info, nullptr, &instance), VK_SUCCESS);
    VkDebugUtilsMessengerCreateInfoEXT m{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    m.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                        VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    m.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                    VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT;
    m.pfnUserCallback = hostMessenger;
    m.pUserData = &messages;
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT"));
    EXPECT_EQ(create(instance, &m, nullptr, &messenger), VK_SUCCESS);
    uint32_t n = 1;
    vkEnumeratePhysicalDevices(instance, &n, &physical);
    uint32_t families = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical, &families, nullptr);
    std::vector<VkQueueFamilyProperties> props(families);
    vkGetPhysicalDeviceQueueFamilyProperties(physical, &families, props.data());
    while (!(props[family].queueFlags & VK_QUEUE_COMPUTE_BIT)) ++family;
    const float priority = 1;
    VkDeviceQueueCreateInfo q{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    q.queueFamilyIndex = family;
    q.queueCount = 1;
    q.pQueuePriorities = &priority;
    VkDeviceCreateInfo d{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    d.queueCreateInfoCount = 1;
    d.pQueueCreateInfos = &q;
    EXPECT_EQ(vkCreateDevice(physical, &d, nullptr, &device), VK_SUCCESS);
    vkGetDeviceQueue(device, family, 0, &queue);
  }
  void destroyDevice() {
    if (device) vkDestroyDevice(device, nullptr);
    device = VK_NULL_HANDLE;
  }
  ~HostApplication() {
    destroyDevice();
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    destroy(instance, messenger, nullptr);
    vkDestroyInstance(instance, nullptr);
  }
};

TEST(GpuAdopt, RunsOnTheHostDeviceAndDestroysNoneOfItsHandles) {
  HostApplication host;
  ASSERT_NE(host.device, VK_NULL_HANDLE);
  const Rig rig = makeBenchRig(4);
  const VoxelLut lut(rig, VoxelGrid::benchVolume(kTwoInch));
  std::vector<cv::Mat> masks;
  for (const Camera& c : rig.cameras) {
    cv::Mat m(c.height, c.width, CV_8U, cv::Scalar(0));
    cv::circle(m, cv::Point(320, 240), 50, cv::Scalar(255), -1);
    masks.push_back(m);
  }
  VoxelList expected, got;
  carveHull(lut, masks, expected);
  {
    auto ctx = GpuContext::adopt({host.instance, host.physical, host.device, host.queue,
                                  host.family});
    EXPECT_FALSE(ctx->ownsDevice());
    detail::GpuCarveStage stage(*ctx, lut);
    stage.carve(masks, got);
  }  // hulltrack's context and stage are gone; the host's handles must all still work
  EXPECT_EQ(got.indices, expected.indices);
  EXPECT_EQ(vkDeviceWaitIdle(host.device), VK_SUCCESS);
  EXPECT_EQ(vkQueueWaitIdle(host.queue), VK_SUCCESS);
  VkBufferCreateInfo b{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  b.size = 64;
  b.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer buffer = VK_NULL_HANDLE;
  EXPECT_EQ(vkCreateBuffer(host.device, &b, nullptr, &buffer), VK_SUCCESS);
  vkDestroyBuffer(host.device, buffer, nullptr);
  // The validation layer reports use of a destroyed handle, and objects hulltrack left
  // behind when the host destroys its device; neither may happen.
  host.destroyDevice();
  EXPECT_TRUE(host.messages.empty()) << host.messages.front();
}

TEST(GpuAdopt, RefusesIncompleteHandles) {
  EXPECT_THROW(GpuContext::adopt({}), Error);
}

}  // namespace
}  // namespace hulltrack
