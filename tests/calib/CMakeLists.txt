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
tsattitude_add_test(calib_journal_test SOURCES journal_test.cpp plan_duration_test.cpp
  DEPS tsattitude::calib tsattitude::formats tsattitude::sim_devices)
