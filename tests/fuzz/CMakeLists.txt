# libFuzzer targets (README "Sanitizers and fuzzers"), built only with
# HULLTRACK_BUILD_FUZZERS=ON in a build directory of their own (cmake/Sanitizers.cmake).
# bench/fuzz.sh builds, seeds and runs one.

# The parsers under test and the library files they reach, compiled again for the
# fuzzers alone (coverage-instrumented) rather than the whole library, which would
# instrument the GPU, tracker and pipeline code for nothing. A link error here means a
# parser now calls into another file: add that file to the list.
set(HULLTRACK_FUZZ_LIBRARY_SOURCES core/camera.cpp core/dataset.cpp core/frame_source.cpp
    core/rig.cpp calib/formats.cpp calib/internal.cpp eval/joint_file.cpp synth/bvh.cpp)
list(TRANSFORM HULLTRACK_FUZZ_LIBRARY_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/src/)
add_library(hulltrack_fuzz_parsers STATIC ${HULLTRACK_FUZZ_LIBRARY_SOURCES})
target_include_directories(hulltrack_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hulltrack_fuzz_parsers PUBLIC Eigen3::Eigen ${OpenCV_LIBS}
                      nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(hulltrack_fuzz_parsers PRIVATE -ffp-contract=off)

add_library(hulltrack_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(hulltrack_fuzz_support PUBLIC hulltrack_fuzz_parsers)
target_include_directories(hulltrack_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set(HULLTRACK_FUZZERS bvh rig dataset joint_file calib frame_source)
foreach(name IN LISTS HULLTRACK_FUZZERS)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE hulltrack_fuzz_support)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_dataset PRIVATE nlohmann_json::nlohmann_json)

# Writes the seed corpora (make_seeds.cpp).
add_executable(fuzz_seeds make_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE hulltrack_fuzz_support)
