smarticles_add_bench(field SOURCES restriction.cpp LIBS smarticles::field)
