# Compiles every shaders/*.comp with glslang into SPIR-V in the build tree and embeds each
# as a uint32_t array in a generated header (Kompute style): nothing is written into the
# source tree and nothing is compiled at run time.
set(HYPOTRACK_SHADER_INCLUDE_DIR ${PROJECT_BINARY_DIR}/generated)
file(GLOB HYPOTRACK_SHADER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.comp)
file(GLOB HYPOTRACK_SHADER_INCLUDES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
set(_headers)
foreach(_src ${HYPOTRACK_SHADER_SOURCES})
  get_filename_component(_name ${_src} NAME_WE)
  set(_spv ${PROJECT_BINARY_DIR}/shaders/${_name}.spv)
  set(_hdr ${HYPOTRACK_SHADER_INCLUDE_DIR}/shaders/${_name}.spv.h)
  add_custom_command(OUTPUT ${_hdr}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/shaders ${HYPOTRACK_SHADER_INCLUDE_DIR}/shaders
    COMMAND ${GLSLANG_VALIDATOR} --target-env vulkan1.2 -I${PROJECT_SOURCE_DIR}/shaders -o ${_spv} ${_src}
    COMMAND ${CMAKE_COMMAND} -DSPV=${_spv} -DHDR=${_hdr} -DNAME=${_name} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedSpirv.cmake
    DEPENDS ${_src} ${HYPOTRACK_SHADER_INCLUDES} ${PROJECT_SOURCE_DIR}/cmake/EmbedSpirv.cmake
    COMMENT "glslang: ${_name}.comp -> SPIR-V header" VERBATIM)
  list(APPEND _headers ${_hdr})
endforeach()
add_custom_target(hypotrack_shaders DEPENDS ${_headers})
