add_library(smarticles_agents
  polygon_processor.cpp)
add_library(smarticles::agents ALIAS smarticles_agents)
target_include_directories(smarticles_agents PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smarticles_agents PUBLIC smarticles::blackboard)
target_compile_options(smarticles_agents PRIVATE ${SMARTICLES_WARNINGS})
