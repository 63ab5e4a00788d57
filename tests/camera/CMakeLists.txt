# Camera tests. Everything that talks GigE Vision over loopback shares UDP port 3956 on 127.0.0.1 (Aravis's fake
# camera binds only to an interface's own address, and lo has just 127.0.0.1), so those tests hold the ctest
# RESOURCE_LOCK gige_loopback and never run concurrently; tsattitude_add_test has no way to pass it, hence the
# local copy below. (One label only: gtest_discover_tests flattens a list value into property/value pairs.)
function(camera_add_gige_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main tsattitude_warnings)
  target_compile_definitions(${name} PRIVATE
    TSATTITUDE_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
    TSATTITUDE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    TSATTITUDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS camera RESOURCE_LOCK gige_loopback)
endfunction()

find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
tsattitude_add_test(camera_test
  SOURCES frame_source_test.cpp pixel_convert_test.cpp v4l2_source_test.cpp replay_source_test.cpp
  DEPS tsattitude::camera opencv_core opencv_imgcodecs LABELS camera)
target_include_directories(camera_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
camera_add_gige_test(camera_aravis_test SOURCES aravis_source_test.cpp sim_camera_centroid_test.cpp
  DEPS tsattitude::camera tsattitude::sim_camera TIMEOUT 120)
camera_add_gige_test(camera_probe_test SOURCES probe_camera_test.cpp TIMEOUT 120)
add_dependencies(camera_probe_test tsattitude)
camera_add_gige_test(camera_alloc_test SOURCES camera_alloc_test.cpp
  DEPS tsattitude::camera tsattitude::sim_camera TIMEOUT 120)
