# The camera module: FrameSource and its backends (Aravis, V4L2, replay). Aravis/glib, linux/videodev2.h and
# OpenCV stay private to aravis_*.cpp, v4l2_*.cpp and replay_*.cpp.
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
tsattitude_add_library(camera
  SOURCES frame_source.cpp aravis_source.cpp v4l2_source.cpp replay_source.cpp pixel_convert.cpp
  DEPS tsattitude::base
  PRIVATE_DEPS PkgConfig::ARAVIS opencv_core opencv_imgcodecs)
target_include_directories(tsattitude_camera SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
