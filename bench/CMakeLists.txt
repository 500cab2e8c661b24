file(GLOB HULLTRACK_BENCH_SOURCES CONFIGURE_DEPENDS bench_*.cpp)
foreach(src IN LISTS HULLTRACK_BENCH_SOURCES)
  get_filename_component(name "${src}" NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hulltrack benchmark::benchmark Vulkan::Vulkan)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    HULLTRACK_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endforeach()
