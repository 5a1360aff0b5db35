smarticles_add_test(agents
  SOURCES test_polygon_processor.cpp test_tracing.cpp
  LIBS smarticles::agents)
