# The parser fuzz targets (docs/hardening.md). Each <name>_fuzz.cpp defines LLVMFuzzerTestOneInput.
# In the normal build it is linked with replay_main.cpp into <name>_replay, and a ctest replays
# the saved corpus (corpus/<name>) and every crash reproducer (reproducers/<name>) through it.
# With HYPOTRACK_FUZZ (the `fuzz` preset: clang-14) it is also a libFuzzer executable, linked
# with the parser layers (util, model, io) built with coverage, ASan and UBSan.
set(HYPOTRACK_FUZZ_TARGETS bvh calibration qualisys body_mapping)

if(HYPOTRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HYPOTRACK_FUZZ needs clang (cmake --preset fuzz)")
  endif()
  set(_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  file(GLOB _parser_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/util/*.cpp
       ${PROJECT_SOURCE_DIR}/src/model/*.cpp ${PROJECT_SOURCE_DIR}/src/io/*.cpp)
  add_library(hypotrack_fuzz_parsers STATIC ${_parser_sources})
  target_include_directories(hypotrack_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/include
    PRIVATE ${PROJECT_SOURCE_DIR}/src ${HYPOTRACK_SHADER_INCLUDE_DIR})
  target_compile_definitions(hypotrack_fuzz_parsers PRIVATE $<TARGET_PROPERTY:hypotrack_core,COMPILE_DEFINITIONS>)
  target_compile_options(hypotrack_fuzz_parsers PUBLIC -fsanitize=fuzzer-no-link ${_sanitizers})
  target_link_libraries(hypotrack_fuzz_parsers PUBLIC glm::glm ${OpenCV_LIBS} PRIVATE yaml-cpp fmt::fmt)
endif()

foreach(name ${HYPOTRACK_FUZZ_TARGETS})
  if(HYPOTRACK_BUILD_TESTS)
    add_executable(${name}_replay ${name}_fuzz.cpp replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE hypotrack::core hypotrack_warnings hypotrack_sanitizers)
    target_compile_definitions(${name}_replay PRIVATE HYPOTRACK_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    add_test(NAME fuzz_replay_${name}
             COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/reproducers/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 120)
  endif()
  if(HYPOTRACK_FUZZ)
    add_executable(${name}_fuzz ${name}_fuzz.cpp)
    target_link_libraries(${name}_fuzz PRIVATE hypotrack_fuzz_parsers)
    target_compile_definitions(${name}_fuzz PRIVATE HYPOTRACK_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer ${_sanitizers})
  endif()
endforeach()
