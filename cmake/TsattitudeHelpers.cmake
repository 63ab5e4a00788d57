# tsattitude_add_library(<module> SOURCES … [DEPS …] [PRIVATE_DEPS …])
#   A static library tsattitude_<module> (alias tsattitude::<module>) with the public headers under
#   include/tsattitude/<module>/ and private headers beside its sources.
function(tsattitude_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(tsattitude_${module} STATIC ${ARG_SOURCES})
  add_library(tsattitude::${module} ALIAS tsattitude_${module})
  target_include_directories(tsattitude_${module}
    PUBLIC ${CMAKE_SOURCE_DIR}/include
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(tsattitude_${module} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS} tsattitude_warnings)
  set_target_properties(tsattitude_${module} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# tsattitude_add_test(<name> SOURCES … [DEPS …] [LABELS …] [TIMEOUT s])
#   A GoogleTest executable whose tests ctest discovers when it runs them (not at build time).
function(tsattitude_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main tsattitude_warnings)
  target_compile_definitions(${name} PRIVATE
    TSATTITUDE_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
    TSATTITUDE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    TSATTITUDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
endfunction()

# tsattitude_add_program(<name> SOURCES … [DEPS …])
function(tsattitude_add_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} tsattitude_warnings)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()
