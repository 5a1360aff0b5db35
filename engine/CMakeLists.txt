add_library(smarticles_engine
  manager.cpp
  visibility.cpp
  features_json.cpp)
add_library(smarticles::engine ALIAS smarticles_engine)
target_include_directories(smarticles_engine PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smarticles_engine PUBLIC smarticles::agents PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(smarticles_engine PRIVATE ${SMARTICLES_WARNINGS})
