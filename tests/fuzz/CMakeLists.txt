# libFuzzer targets, one per byte-fed parser (fuzz preset: clang, -fsanitize=fuzzer-no-link,address,undefined).
# Each is also a ctest test (label "fuzz") that runs it for a short while on its seed corpus in tests/data/fuzz/.
if(NOT TSATTITUDE_FUZZ)
  return()
endif()
set(TSATTITUDE_FUZZ_SECONDS 10 CACHE STRING "How long each fuzz target runs under ctest")
set(fuzz_targets geocom_reply_fuzz jewell_ascii_fuzz bcd68_fuzz nivel_fuzz acl_reply_fuzz acl_command_fuzz)
foreach(target IN LISTS fuzz_targets)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE tsattitude::sim_devices tsattitude::devices tsattitude_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work/${target})
  file(MAKE_DIRECTORY ${work}/corpus)
  # The first corpus folder (in the build tree) receives new inputs; the seeds in the source tree are only read.
  add_test(NAME fuzz.${target}
           COMMAND ${target} -max_total_time=${TSATTITUDE_FUZZ_SECONDS} -rss_limit_mb=1024 -artifact_prefix=${work}/
                   ${work}/corpus ${CMAKE_SOURCE_DIR}/tests/data/fuzz/${target}
           WORKING_DIRECTORY ${work})
  set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz TIMEOUT 120)
endforeach()
# What the fuzz build preset builds: only the fuzz targets, not the whole project a third time.
add_custom_target(fuzz_all DEPENDS ${fuzz_targets})
