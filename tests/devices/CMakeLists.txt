tsattitude_add_test(devices_test SOURCES geocom_codec_test.cpp device_health_test.cpp inclinometer_codecs_test.cpp DEPS tsattitude::devices TIMEOUT 120)
