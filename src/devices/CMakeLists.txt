tsattitude_add_library(devices
  SOURCES device.cpp geocom_codec.cpp geocom.cpp inclinometer_codecs.cpp inclinometer.cpp acl.cpp registry.cpp
  DEPS tsattitude::serial tsattitude::base)
