tsattitude_add_library(formats
  SOURCES calibration.cpp observations.cpp daemon_config.cpp station.cpp yaml_load.cpp yaml_reader.cpp config_reader.cpp
  DEPS tsattitude::base tsattitude::model tsattitude::spot
  PRIVATE_DEPS yaml-cpp)
