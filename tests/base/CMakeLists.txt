tsattitude_add_test(base_test SOURCES base_test.cpp DEPS tsattitude::base)
