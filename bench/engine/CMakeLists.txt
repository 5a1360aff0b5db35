# End-to-end runner: a table of wall time, field evaluations, steps/s and
# thread scaling for sphere clusters and the pear.
add_executable(bench_engine end_to_end.cpp)
target_link_libraries(bench_engine PRIVATE smarticles::engine)
target_include_directories(bench_engine PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(bench_engine PRIVATE ${SMARTICLES_WARNINGS})
target_compile_definitions(bench_engine PRIVATE SMARTICLES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
