# OpenCV's modules as the imported targets opencv_<module>, listed in OpenCV_LIBS: through
# OpenCVConfig.cmake where it is installed (Debian's libopencv-dev, which pulls in every module),
# else from the per-module packages scripts/setup.sh installs (libopencv-core-dev, ...: headers
# and libraries, no config). Included by CMakeLists.txt and by the installed hypotrackConfig.cmake.
set(HYPOTRACK_OPENCV_MODULES core imgproc imgcodecs videoio calib3d video)
find_package(OpenCV QUIET COMPONENTS ${HYPOTRACK_OPENCV_MODULES})
if(NOT OpenCV_FOUND)
  find_path(HYPOTRACK_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  set(OpenCV_LIBS)
  foreach(_module ${HYPOTRACK_OPENCV_MODULES})
    find_library(HYPOTRACK_OPENCV_${_module}_LIBRARY opencv_${_module} REQUIRED)
    if(NOT TARGET opencv_${_module})
      add_library(opencv_${_module} UNKNOWN IMPORTED)
      set_target_properties(opencv_${_module} PROPERTIES
        IMPORTED_LOCATION "${HYPOTRACK_OPENCV_${_module}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${HYPOTRACK_OPENCV_INCLUDE_DIR}")
    endif()
    list(APPEND OpenCV_LIBS opencv_${_module})
  endforeach()
endif()
