# tsattituded: the daemon. It links the daemon module (and what it needs), never the calibration solver.
tsattitude_add_program(tsattituded SOURCES main.cpp DEPS tsattitude::daemon tsattitude::formats CLI11::CLI11)
# The unit and the documented example configuration. The unit starts /usr/bin/tsattituded with
# /etc/tsattitude/tsattituded.yaml: package with CMAKE_INSTALL_PREFIX=/usr (then SYSCONFDIR is /etc).
# Also as the component "daemon", so that `cmake --install … --component daemon` places just these.
install(TARGETS tsattituded RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT daemon)
install(FILES ${CMAKE_SOURCE_DIR}/config/tsattituded.service DESTINATION lib/systemd/system COMPONENT daemon)
install(FILES ${CMAKE_SOURCE_DIR}/config/tsattituded.yaml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/tsattitude
  COMPONENT daemon)
