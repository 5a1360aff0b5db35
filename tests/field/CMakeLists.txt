smarticles_add_test(field
  SOURCES test_primitives.cpp
  LIBS smarticles::field)
