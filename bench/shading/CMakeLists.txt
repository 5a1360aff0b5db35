# Colour accents on the rough mesh: round polylines of 10 to 10 000 points
# and by primitive, on the pear.
smarticles_add_bench(shading SOURCES bench_shading.cpp LIBS smarticles::engine)
target_compile_definitions(bench_shading PRIVATE SMARTICLES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
