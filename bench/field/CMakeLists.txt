smarticles_add_bench(field SOURCES restriction.cpp curvature.cpp LIBS smarticles::field)
target_compile_definitions(bench_field PRIVATE SMARTICLES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
