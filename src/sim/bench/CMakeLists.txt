# The bench physics of the virtual bench (include/tsattitude/sim/bench.h).
set(sim_bench_deps tsattitude::model)
if(TARGET tsattitude::formats)
  list(APPEND sim_bench_deps tsattitude::formats)
endif()
add_library(tsattitude_sim_bench STATIC bench.cpp)
add_library(tsattitude::sim_bench ALIAS tsattitude_sim_bench)
target_include_directories(tsattitude_sim_bench PUBLIC ${CMAKE_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tsattitude_sim_bench PUBLIC ${sim_bench_deps} PRIVATE nlohmann_json::nlohmann_json tsattitude_warnings)
