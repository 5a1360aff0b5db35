smarticles_add_test(blackboard
  SOURCES test_blackboard.cpp test_priority.cpp test_polygoniser.cpp
  LIBS smarticles::blackboard)
