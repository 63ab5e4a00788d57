tsattitude_add_library(formats
  SOURCES calibration.cpp observations.cpp daemon_config.cpp plan_grid.cpp station.cpp yaml_load.cpp
  DEPS tsattitude::base tsattitude::model
  PRIVATE_DEPS yaml-cpp)
