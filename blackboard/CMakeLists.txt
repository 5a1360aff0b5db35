add_library(smarticles_blackboard
  blackboard.cpp
  priority.cpp
  polygoniser.cpp
  mesh.cpp)
add_library(smarticles::blackboard ALIAS smarticles_blackboard)
target_include_directories(smarticles_blackboard PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smarticles_blackboard PUBLIC smarticles::field TBB::tbb)
target_compile_options(smarticles_blackboard PRIVATE ${SMARTICLES_WARNINGS})
