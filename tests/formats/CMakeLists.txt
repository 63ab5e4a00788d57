tsattitude_add_test(formats_test SOURCES calibration_test.cpp daemon_config_test.cpp observations_test.cpp yaml_robustness_test.cpp DEPS tsattitude::formats)
tsattitude_add_test(station_formats_test SOURCES station_test.cpp DEPS tsattitude::formats nlohmann_json::nlohmann_json)
