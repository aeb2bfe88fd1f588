# The parser fuzz targets (docs/hardening.md). Each <name>_fuzz.cpp defines LLVMFuzzerTestOneInput.
# In the normal build it is linked with replay_main.cpp into <name>_replay, and a ctest replays
# the saved corpus (corpus/<name>) and every crash reproducer (reproducers/<name>) through it.
# With HYPOTRACK_FUZZ (the `fuzz` preset: clang-14) it is also a libFuzzer executable, linked
# with the parsers' sources built with coverage, ASan and UBSan: the util, model and io layers
# (TRC included), the likelihood configuration, the batch manifest and checkpoints, and the keypoint
# JSON import. pose_json reads through the tracker (track/tracker.cpp), which needs the whole
# library: it links hypotrack_core, built with the same flags.
set(HYPOTRACK_FUZZ_TARGETS bvh calibration qualisys body_mapping likelihood_config pose_json manifest checkpoint
    keypoints_json trc)

if(HYPOTRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HYPOTRACK_FUZZ needs clang (cmake --preset fuzz)")
  endif()
  set(_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  file(GLOB _parser_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/util/*.cpp
       ${PROJECT_SOURCE_DIR}/src/model/*.cpp ${PROJECT_SOURCE_DIR}/src/io/*.cpp)
  list(APPEND _parser_sources ${PROJECT_SOURCE_DIR}/src/likelihood/config.cpp ${PROJECT_SOURCE_DIR}/src/batch/manifest.cpp
       ${PROJECT_SOURCE_DIR}/src/batch/checkpoint.cpp ${PROJECT_SOURCE_DIR}/src/batch/sha256.cpp
       ${PROJECT_SOURCE_DIR}/src/keypoints/openpose_import.cpp)
  add_library(hypotrack_fuzz_parsers STATIC ${_parser_sources})
  target_include_directories(hypotrack_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/include
    PRIVATE ${PROJECT_SOURCE_DIR}/src ${HYPOTRACK_SHADER_INCLUDE_DIR})
  target_compile_definitions(hypotrack_fuzz_parsers PRIVATE $<TARGET_PROPERTY:hypotrack_core,COMPILE_DEFINITIONS>)
  target_compile_options(hypotrack_fuzz_parsers PUBLIC -fsanitize=fuzzer-no-link ${_sanitizers})
  target_include_directories(hypotrack_fuzz_parsers SYSTEM PRIVATE ${LIBAV_INCLUDE_DIR})
  target_link_libraries(hypotrack_fuzz_parsers PUBLIC glm::glm ${OpenCV_LIBS} nlohmann_json::nlohmann_json
    PRIVATE yaml-cpp fmt::fmt ${LIBAV_LIBRARIES})
  target_compile_options(hypotrack_core PRIVATE -fsanitize=fuzzer-no-link ${_sanitizers})
endif()

foreach(name ${HYPOTRACK_FUZZ_TARGETS})
  if(HYPOTRACK_BUILD_TESTS)
    add_executable(${name}_replay ${name}_fuzz.cpp replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE hypotrack::core hypotrack_warnings hypotrack_sanitizers)
    target_compile_definitions(${name}_replay PRIVATE HYPOTRACK_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    set(_inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/reproducers/${name})   # none yet for a target nothing failed on
      list(APPEND _inputs ${CMAKE_CURRENT_SOURCE_DIR}/reproducers/${name})
    endif()
    add_test(NAME fuzz_replay_${name} COMMAND ${name}_replay ${_inputs})
    set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 120 LABELS unit)
  endif()
  if(HYPOTRACK_FUZZ)
    add_executable(${name}_fuzz ${name}_fuzz.cpp)
    if(name STREQUAL "pose_json")
      target_link_libraries(${name}_fuzz PRIVATE hypotrack::core)
      target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer-no-link ${_sanitizers})
    else()
      target_link_libraries(${name}_fuzz PRIVATE hypotrack_fuzz_parsers)
    endif()
    target_compile_definitions(${name}_fuzz PRIVATE HYPOTRACK_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer ${_sanitizers})
  endif()
endforeach()
