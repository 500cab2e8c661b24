# hulltrack_embed_shaders(TARGET target SOURCES a.comp b.comp ...)
#
# Compiles each GLSL compute shader to SPIR-V with glslangValidator at build time and
# emits a C header `<name>_spv.h` (array `<name>_spv`, uint32_t words) into the build
# tree, never the source tree. `--depfile` makes an #include'd GLSL file trigger a rebuild.
# The generated directory is added to the target's private include path, so sources
# include the shader as `#include "carve_spv.h"`.
find_program(GLSLANG_VALIDATOR NAMES glslangValidator glslang REQUIRED)

function(hulltrack_embed_shaders)
  cmake_parse_arguments(ARG "" "TARGET" "SOURCES" ${ARGN})
  set(out_dir "${CMAKE_CURRENT_BINARY_DIR}/generated/shaders")
  file(MAKE_DIRECTORY "${out_dir}")
  set(headers "")
  foreach(src IN LISTS ARG_SOURCES)
    get_filename_component(abs "${src}" ABSOLUTE)
    get_filename_component(name "${src}" NAME_WE)
    set(header "${out_dir}/${name}_spv.h")
    add_custom_command(
      OUTPUT "${header}"
      COMMAND "${GLSLANG_VALIDATOR}" -V --target-env vulkan1.1 --quiet
              --vn "${name}_spv" --depfile "${header}.d" -o "${header}" "${abs}"
      DEPENDS "${abs}"
      DEPFILE "${header}.d"
      COMMENT "Compiling shader ${name}.comp to SPIR-V"
      VERBATIM)
    list(APPEND headers "${header}")
  endforeach()
  add_custom_target(${ARG_TARGET}_shaders DEPENDS ${headers})
  add_dependencies(${ARG_TARGET} ${ARG_TARGET}_shaders)
  target_include_directories(${ARG_TARGET} PRIVATE "${out_dir}")
endfunction()
