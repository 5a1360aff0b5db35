smarticles_add_module(agents
  SOURCES surface_probe.cpp polygon_processor.cpp smarticle.cpp team.cpp builtin_behaviours.cpp polygon_roles.cpp contour_tracer.cpp dual_tracker.cpp explorer.cpp steering.cpp flocking.cpp
  PUBLIC smarticles::blackboard)
