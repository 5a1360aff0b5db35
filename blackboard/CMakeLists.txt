smarticles_add_module(blackboard
  SOURCES blackboard.cpp priority.cpp polygoniser.cpp mesh.cpp
  PUBLIC smarticles::field TBB::tbb)
