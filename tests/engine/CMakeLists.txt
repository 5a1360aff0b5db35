smarticles_add_test(engine
  SOURCES test_engine.cpp test_mechanisms.cpp
  LIBS smarticles::engine)
