smarticles_add_test(style
  SOURCES test_style.cpp
  LIBS smarticles::style)
