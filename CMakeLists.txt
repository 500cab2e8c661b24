cmake_minimum_required(VERSION 3.25)
project(hulltrack VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Real-time markerless multi-camera human motion capture on Vulkan compute")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HULLTRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HULLTRACK_BUILD_BENCH "Build the Google Benchmark programs" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(EmbedShaders)
include(Sanitizers)  # HULLTRACK_SANITIZE, HULLTRACK_BUILD_FUZZERS

find_package(Threads REQUIRED)
find_package(Vulkan REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio video calib3d aruco)
find_package(tomlplusplus 3 REQUIRED)  # calibration.toml; used header-only (src/calib)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)

add_subdirectory(src)

if(HULLTRACK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HULLTRACK_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(HULLTRACK_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# Package like a library: find_package(hulltrack) then link hulltrack::hulltrack.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS hulltrack hulltrack_cli EXPORT hulltrackTargets)
install(DIRECTORY include/hulltrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT hulltrackTargets NAMESPACE hulltrack::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hulltrack)
configure_package_config_file(cmake/hulltrackConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/hulltrackConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hulltrack)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/hulltrackConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/hulltrackConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/hulltrackConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hulltrack)
