# The calibration solver. Ceres is a private dependency: its headers never reach a public header, and only
# tsattitude-calibrate, its tests and the benchmarks link this library (the daemon never does).
find_package(Ceres REQUIRED)
set(calib_deps tsattitude::model)
if(TARGET tsattitude::formats)
  list(APPEND calib_deps tsattitude::formats)
endif()
tsattitude_add_library(calib
  SOURCES calibrate.cpp imaging_problem.cpp sensor.cpp
  DEPS ${calib_deps}
  PRIVATE_DEPS Ceres::ceres yaml-cpp)
