# One GoogleTest executable per tests/<layer>/<name>_test.cpp (beside the code it tests),
# discovered into CTest case by case.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(hypotrack_test_support INTERFACE)
target_include_directories(hypotrack_test_support INTERFACE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(hypotrack_test_support INTERFACE
  HYPOTRACK_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  HYPOTRACK_SHARED_DATA="${HYPOTRACK_SHARED_DATA}"
  HYPOTRACK_CLI="$<TARGET_FILE:hypotrack>")

# Every test has one CTest label, so that a subset runs alone (`ctest -L unit`, README):
#   unit  the library's tests and the fuzz replays, in process;
#   cli   tests/cli: runs of the built binary;
#   slow  the executables below and the installed-package test, whose tests take several seconds
#         to a minute each: whole tracked sequences, batch runs, the largest Vulkan images, MoveNet runs,
#         scripts/gpu-check.sh. A unit or cli test takes about a second at most.
set(HYPOTRACK_SLOW_TESTS tracker_test device_loss_test corrupt_frame_test pose2sim_first_pose_test
    vulkan_large_roi_test gpu_check_test track_cli_test batch_cli_test detector_test keypoints_cli_test init_cli_test
    silhouette_init_test)

file(GLOB_RECURSE HYPOTRACK_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${HYPOTRACK_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name IN_LIST HYPOTRACK_SLOW_TESTS)
    set(label slow)
  elseif(src MATCHES "/tests/cli/")
    set(label cli)
  else()
    set(label unit)
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hypotrack::core hypotrack_test_support GTest::gtest GTest::gtest_main GTest::gmock
    nlohmann_json::nlohmann_json fmt::fmt TBB::tbb embree Vulkan::Vulkan hypotrack_warnings hypotrack_sanitizers)
  target_include_directories(${name} PRIVATE ${HYPOTRACK_SHADER_INCLUDE_DIR})
  add_dependencies(${name} hypotrack)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${label})
endforeach()

add_subdirectory(package)
