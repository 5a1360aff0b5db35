add_library(smarticles_agents
  surface_probe.cpp
  polygon_processor.cpp
  smarticle.cpp
  contour_tracer.cpp
  dual_tracker.cpp
  explorer.cpp)
add_library(smarticles::agents ALIAS smarticles_agents)
target_include_directories(smarticles_agents PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smarticles_agents PUBLIC smarticles::blackboard)
target_compile_options(smarticles_agents PRIVATE ${SMARTICLES_WARNINGS})
