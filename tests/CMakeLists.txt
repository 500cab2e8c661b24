# One GoogleTest file per unit; all are linked into one runner and discovered by ctest.
file(GLOB HULLTRACK_TEST_SOURCES CONFIGURE_DEPENDS test_*.cpp)
add_executable(hulltrack_tests ${HULLTRACK_TEST_SOURCES} test_support.cpp)
target_link_libraries(hulltrack_tests PRIVATE hulltrack GTest::gtest GTest::gtest_main
                      Vulkan::Vulkan nlohmann_json::nlohmann_json fmt::fmt)
target_include_directories(hulltrack_tests PRIVATE ${PROJECT_SOURCE_DIR}/src
                           ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(hulltrack_tests PRIVATE
  HULLTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HULLTRACK_CLI_PATH="$<TARGET_FILE:hulltrack_cli>")
add_dependencies(hulltrack_tests hulltrack_cli)

include(GoogleTest)
# Validation layer on in every test: the GPU context turns each validation message
# into a test failure (see test_support.hpp). In a sanitizer build the run-times' options
# and suppressions come with it (cmake/Sanitizers.cmake).
set(HULLTRACK_TEST_ENV "HULLTRACK_VALIDATION=1" "HULLTRACK_DATA=${PROJECT_SOURCE_DIR}/../shared/data"
    ${HULLTRACK_SANITIZER_ENV})
gtest_discover_tests(hulltrack_tests
  DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${HULLTRACK_TEST_ENV}"
             TIMEOUT 600)

# Package like a library: an outside project builds against the installed package.
add_test(NAME Package.ConsumerBuildsAgainstInstalledLibrary
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
                 -P ${PROJECT_SOURCE_DIR}/cmake/TestConsumer.cmake)
set_tests_properties(Package.ConsumerBuildsAgainstInstalledLibrary PROPERTIES TIMEOUT 300)

# Shaders that only the tests run (gpu::Kernel's bindings).
hulltrack_embed_shaders(TARGET hulltrack_tests SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/texel_widen.comp)

# bench/cpu_share.sh (a share of the machine, for the throughput targets in a slow
# stretch): its refusals, and the quota its command runs under. Skipped without root.
add_test(NAME BenchTools.CpuShareRunsTheCommandUnderTheQuota
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cpu_share_test.sh
                 ${PROJECT_SOURCE_DIR}/bench/cpu_share.sh)
set_tests_properties(BenchTools.CpuShareRunsTheCommandUnderTheQuota PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 60)
