file(GLOB HULLTRACK_BENCH_SOURCES CONFIGURE_DEPENDS bench_*.cpp)
foreach(src IN LISTS HULLTRACK_BENCH_SOURCES)
  get_filename_component(name "${src}" NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hulltrack benchmark::benchmark Vulkan::Vulkan)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    HULLTRACK_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endforeach()

# bench_floor times the background shader against what any shader must do on the device
# (read the frames, write the masks); its shaders live in bench/shaders.
hulltrack_embed_shaders(TARGET bench_floor SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/floor_read_write.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/floor_read_write16.comp
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/floor_model_io.comp
  ${PROJECT_SOURCE_DIR}/shaders/background.comp)
