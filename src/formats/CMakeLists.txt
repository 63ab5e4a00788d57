tsattitude_add_library(formats
  SOURCES calibration.cpp observations.cpp
  DEPS tsattitude::base tsattitude::model
  PRIVATE_DEPS yaml-cpp)
