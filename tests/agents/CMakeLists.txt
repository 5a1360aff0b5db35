smarticles_add_test(agents
  SOURCES test_polygon_processor.cpp test_tracing.cpp test_explorer.cpp test_loop.cpp test_curvature_lines.cpp test_steering.cpp test_silhouettes.cpp
  LIBS smarticles::agents)
