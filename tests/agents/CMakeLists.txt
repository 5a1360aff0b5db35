smarticles_add_test(agents
  SOURCES test_polygon_processor.cpp
  LIBS smarticles::agents)
