smarticles_add_bench(blackboard SOURCES polygonise.cpp updates.cpp LIBS smarticles::blackboard)
target_compile_definitions(bench_blackboard PRIVATE SMARTICLES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
