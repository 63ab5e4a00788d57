tsattitude_add_library(devices
  SOURCES device.cpp geocom_codec.cpp geocom.cpp
  DEPS tsattitude::serial tsattitude::base)
