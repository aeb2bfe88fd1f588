cmake_minimum_required(VERSION 3.25)
project(hypotrack VERSION 0.1.0 LANGUAGES CXX)

# Options default to on only when hypotrack is the top-level project (vk-bootstrap style).
option(HYPOTRACK_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(HYPOTRACK_BUILD_BENCH "Build the Google Benchmark executables" ${PROJECT_IS_TOP_LEVEL})
option(HYPOTRACK_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(HYPOTRACK_TSAN "Build with ThreadSanitizer" OFF)
option(HYPOTRACK_FUZZ "Build the libFuzzer parser targets (clang; cmake --preset fuzz)" OFF)
set(HYPOTRACK_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "The shared real-data folder (optional; tests that need it skip without it)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)

find_package(glm REQUIRED)
find_package(embree 3 REQUIRED)
include(cmake/HypotrackOpenCV.cmake)
find_package(TBB REQUIRED)
find_package(Vulkan REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
# xxHash (Debian's libxxhash-dev), used header-only (XXH_INLINE_ALL) for the batch's checksums.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
# FFmpeg's own libraries (those OpenCV's videoio uses; Debian's libavformat-dev, libavcodec-dev):
# io/frames.cpp decodes alongside VideoCapture to see which frames the decoder marks damaged.
find_path(LIBAV_INCLUDE_DIR libavcodec/avcodec.h REQUIRED)
find_library(AVFORMAT_LIBRARY avformat REQUIRED)
find_library(AVCODEC_LIBRARY avcodec REQUIRED)
find_library(AVUTIL_LIBRARY avutil REQUIRED)
set(LIBAV_LIBRARIES ${AVFORMAT_LIBRARY} ${AVCODEC_LIBRARY} ${AVUTIL_LIBRARY})

# Warnings as an INTERFACE target so consumers of hypotrack::core are not forced to use them.
add_library(hypotrack_warnings INTERFACE)
target_compile_options(hypotrack_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual -Wnull-dereference)

add_library(hypotrack_sanitizers INTERFACE)
if(HYPOTRACK_SANITIZE AND HYPOTRACK_TSAN)
  message(FATAL_ERROR "HYPOTRACK_SANITIZE and HYPOTRACK_TSAN exclude each other")
endif()
set(HYPOTRACK_SANITIZER_LINK "")
if(HYPOTRACK_SANITIZE)
  target_compile_options(hypotrack_sanitizers INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  set(HYPOTRACK_SANITIZER_LINK -fsanitize=address,undefined)
elseif(HYPOTRACK_TSAN)
  target_compile_options(hypotrack_sanitizers INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  set(HYPOTRACK_SANITIZER_LINK -fsanitize=thread)
endif()
target_link_options(hypotrack_sanitizers INTERFACE ${HYPOTRACK_SANITIZER_LINK})

include(cmake/Shaders.cmake)
include(cmake/EmbedData.cmake)

# ---- the command line ---------------------------------------------------------------------
file(GLOB HYPOTRACK_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(hypotrack ${HYPOTRACK_CLI_SOURCES})
# Unity batches of 8 files: each command file instantiates much of CLI11 and nlohmann::json, so
# compiling them together takes about a quarter of the time of one by one. Defined before the
# library so that Ninja starts these three long compiles first rather than last.
set_target_properties(hypotrack PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
target_include_directories(hypotrack PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hypotrack PRIVATE hypotrack::core CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  TBB::tbb hypotrack_warnings hypotrack_sanitizers)
target_compile_definitions(hypotrack PRIVATE HYPOTRACK_VERSION="${PROJECT_VERSION}")

# ---- the library: every .cpp under src/ except the CLI --------------------------------
file(GLOB_RECURSE HYPOTRACK_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
list(FILTER HYPOTRACK_CORE_SOURCES EXCLUDE REGEX "/src/cli/")
add_library(hypotrack_core ${HYPOTRACK_CORE_SOURCES})
add_library(hypotrack::core ALIAS hypotrack_core)
set_target_properties(hypotrack_core PROPERTIES EXPORT_NAME core OUTPUT_NAME hypotrack POSITION_INDEPENDENT_CODE ON)
target_include_directories(hypotrack_core
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src ${HYPOTRACK_SHADER_INCLUDE_DIR})
target_include_directories(hypotrack_core SYSTEM PRIVATE ${XXHASH_INCLUDE_DIR} ${LIBAV_INCLUDE_DIR})
target_link_libraries(hypotrack_core
  PUBLIC glm::glm ${OpenCV_LIBS}
  PRIVATE ${LIBAV_LIBRARIES} embree TBB::tbb Vulkan::Vulkan nlohmann_json::nlohmann_json yaml-cpp fmt::fmt Threads::Threads
          $<BUILD_INTERFACE:hypotrack_warnings> $<BUILD_INTERFACE:hypotrack_sanitizers>)
# An installed sanitized library needs the sanitizer's runtime in whatever links it.
if(HYPOTRACK_SANITIZER_LINK)
  target_link_options(hypotrack_core INTERFACE $<INSTALL_INTERFACE:${HYPOTRACK_SANITIZER_LINK}>)
endif()
target_compile_definitions(hypotrack_core PRIVATE HYPOTRACK_VERSION="${PROJECT_VERSION}"
  HYPOTRACK_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  HYPOTRACK_INSTALLED_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/hypotrack")
# No fused multiply-add contraction: the CPU backends and the shaders must round every
# intersection step alike to agree bit for bit (docs/rendering.md).
target_compile_options(hypotrack_core PRIVATE -ffp-contract=off)
add_dependencies(hypotrack_core hypotrack_shaders)

# ---- install with a package config so find_package(hypotrack) works -----------------------
install(TARGETS hypotrack_core EXPORT hypotrackTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS hypotrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/hypotrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/hypotrack)
# The keypoint detector's Node.js side; `npm ci` there installs its packages (docs/keypoints.md).
install(FILES keypoints/movenet.js keypoints/package.json keypoints/package-lock.json
  DESTINATION ${CMAKE_INSTALL_DATADIR}/hypotrack/keypoints)
install(EXPORT hypotrackTargets NAMESPACE hypotrack:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hypotrack)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/hypotrackConfig.cmake.in
  ${PROJECT_BINARY_DIR}/hypotrackConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hypotrack)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hypotrackConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/hypotrackConfig.cmake ${PROJECT_BINARY_DIR}/hypotrackConfigVersion.cmake
  cmake/HypotrackOpenCV.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hypotrack)

if(HYPOTRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HYPOTRACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HYPOTRACK_BUILD_TESTS OR HYPOTRACK_FUZZ)
  add_subdirectory(fuzz)
endif()
