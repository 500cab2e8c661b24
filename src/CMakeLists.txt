# The library: one folder per room (see ../README.md "Layout"). Sources are picked up
# per room so that adding a file to a room needs no edit here.
file(GLOB HULLTRACK_LIB_SOURCES CONFIGURE_DEPENDS
  core/*.cpp gpu/*.cpp sensor/*.cpp body/*.cpp track/*.cpp synth/*.cpp io/*.cpp
  calib/*.cpp eval/*.cpp pipeline/*.cpp accuracy/*.cpp)
file(GLOB HULLTRACK_SHADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.comp)

add_library(hulltrack ${HULLTRACK_LIB_SOURCES})
add_library(hulltrack::hulltrack ALIAS hulltrack)
target_include_directories(hulltrack
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hulltrack
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE Vulkan::Vulkan glm::glm nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
# -Wno-missing-field-initializers: Vulkan structs are zero-filled with `T x{sType};`.
target_compile_options(hulltrack PRIVATE -Wall -Wextra -Wno-missing-field-initializers
  # The CPU twins round as the shaders do (VoxelGrid::centreFloat): no contracted FMAs.
  -ffp-contract=off)
set_target_properties(hulltrack PROPERTIES POSITION_INDEPENDENT_CODE ON)
hulltrack_embed_shaders(TARGET hulltrack SOURCES ${HULLTRACK_SHADERS})

file(GLOB HULLTRACK_CLI_SOURCES CONFIGURE_DEPENDS cli/*.cpp)
add_executable(hulltrack_cli ${HULLTRACK_CLI_SOURCES})
set_target_properties(hulltrack_cli PROPERTIES OUTPUT_NAME hulltrack)
target_link_libraries(hulltrack_cli PRIVATE hulltrack CLI11::CLI11 nlohmann_json::nlohmann_json
                      fmt::fmt)
target_include_directories(hulltrack_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(hulltrack_cli PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
