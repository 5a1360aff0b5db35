# Google Benchmark suites, one folder per scenario.
function(smarticles_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(bench_${name} ${B_SOURCES})
  target_link_libraries(bench_${name} PRIVATE benchmark::benchmark ${B_LIBS})
  target_include_directories(bench_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(bench_${name} PRIVATE ${SMARTICLES_WARNINGS})
endfunction()

add_subdirectory(field)
add_subdirectory(blackboard)
add_subdirectory(engine)
add_subdirectory(shading)
