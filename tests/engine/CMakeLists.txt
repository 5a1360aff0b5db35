smarticles_add_test(engine
  SOURCES test_engine.cpp
  LIBS smarticles::engine)
