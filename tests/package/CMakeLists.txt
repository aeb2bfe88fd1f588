# Installs hypotrack into a scratch prefix and builds a tiny outside project against it with
# find_package(hypotrack): the exported package config must work for real users.
add_test(NAME package.find_package
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_test
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_package_test.cmake)
set_tests_properties(package.find_package PROPERTIES TIMEOUT 600 LABELS slow)
