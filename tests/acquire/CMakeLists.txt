tsattitude_add_test(acquire_test SOURCES acquire_test.cpp
  DEPS tsattitude::acquire tsattitude::calib nlohmann_json::nlohmann_json)
