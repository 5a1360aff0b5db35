smarticles_add_test(engine
  SOURCES test_engine.cpp test_mechanisms.cpp test_outlines.cpp test_illustration.cpp test_shading.cpp
  LIBS smarticles::engine)
