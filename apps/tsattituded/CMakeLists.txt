# tsattituded: the daemon. It links the daemon module (and what it needs), never the calibration solver.
tsattitude_add_program(tsattituded SOURCES main.cpp DEPS tsattitude::daemon tsattitude::formats CLI11::CLI11)
