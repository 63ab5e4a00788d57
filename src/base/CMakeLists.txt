tsattitude_add_library(base
  SOURCES clock.cpp file.cpp log.cpp parse.cpp unique_fd.cpp
  DEPS Threads::Threads)
