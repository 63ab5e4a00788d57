tsattitude_add_test(calib_solver_test SOURCES solver_test.cpp
  DEPS tsattitude::calib tsattitude::formats tsattitude::model nlohmann_json::nlohmann_json)
tsattitude_add_test(calib_sensor_plan_test SOURCES sensor_test.cpp plan_test.cpp
  DEPS tsattitude::calib tsattitude::sim_bench tsattitude::formats)
tsattitude_add_test(calib_honest_sigma_test SOURCES honest_sigma_test.cpp
  DEPS tsattitude::calib tsattitude::sim_bench tsattitude::formats TIMEOUT 600)
tsattitude_add_test(calibrate_cli_test SOURCES calibrate_cli_test.cpp
  DEPS tsattitude::formats nlohmann_json::nlohmann_json)
add_dependencies(calibrate_cli_test tsattitude-calibrate tsattitude-sim)
tsattitude_add_test(calib_report_test SOURCES report_test.cpp DEPS tsattitude::base TIMEOUT 300)
add_dependencies(calib_report_test tsattitude-calibrate)
tsattitude_add_test(calib_journal_test SOURCES journal_test.cpp journal_full_test.cpp plan_duration_test.cpp
  DEPS tsattitude::calib tsattitude::formats tsattitude::sim_devices)
# The bench runs against the virtual bench: each holds the GigE loopback lock (the fake camera's UDP 3956 on
# 127.0.0.1, as tests/camera/CMakeLists.txt explains); tsattitude_add_test cannot pass it, hence the local form. One
# binary per bench scenario, so that each stays well under a minute.
foreach(t bench_run bench_resume bench_roll bench_faults)
  add_executable(calib_${t}_test ${t}_test.cpp)
  target_include_directories(calib_${t}_test PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(calib_${t}_test PRIVATE tsattitude::calib tsattitude::formats nlohmann_json::nlohmann_json
                        yaml-cpp GTest::gtest GTest::gtest_main tsattitude_warnings)
  target_compile_definitions(calib_${t}_test PRIVATE TSATTITUDE_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
    TSATTITUDE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" TSATTITUDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(calib_${t}_test tsattitude-calibrate tsattitude-sim)
  gtest_discover_tests(calib_${t}_test DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 300 LABELS calib RESOURCE_LOCK gige_loopback)
endforeach()
