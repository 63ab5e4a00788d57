tsattitude_add_test(daemon_test
  SOURCES alignment_test.cpp config_test.cpp event_loop_test.cpp pipeline_test.cpp
  DEPS tsattitude::daemon tsattitude::formats)
# tsattituded as a process on loopback: the protocol, limits, truth, gpsd clients, signals.
tsattitude_add_test(daemon_process_test SOURCES daemon_process_test.cpp
  DEPS tsattitude::daemon tsattitude::formats nlohmann_json::nlohmann_json TIMEOUT 120)
add_dependencies(daemon_process_test tsattituded tsattitude)
tsattitude_add_test(daemon_systemd_test SOURCES systemd_test.cpp DEPS nlohmann_json::nlohmann_json tsattitude::base
  TIMEOUT 120)
add_dependencies(daemon_systemd_test tsattituded tsattitude)
# Against the virtual sensor (tsattitude-sim devices --bench --motion): the fake GigE camera binds 127.0.0.1:3956,
# so these hold RESOURCE_LOCK gige_loopback (one label only: gtest_discover_tests flattens a list value into
# property/value pairs and drops the lock; see tests/camera/CMakeLists.txt).
function(daemon_add_devices_test name label)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE tsattitude::base nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main
                        tsattitude_warnings)
  target_compile_definitions(${name} PRIVATE TSATTITUDE_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
    TSATTITUDE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" TSATTITUDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${name} tsattituded tsattitude-sim)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 240 LABELS ${label} RESOURCE_LOCK gige_loopback)
endfunction()
daemon_add_devices_test(daemon_devices_e2e_test daemon devices_e2e_test.cpp)
daemon_add_devices_test(daemon_demo_test daemon demo_test.cpp)
add_dependencies(daemon_demo_test tsattitude)
daemon_add_devices_test(daemon_devices_fault_test fault devices_fault_test.cpp)
