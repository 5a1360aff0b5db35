smarticles_add_module(engine
  SOURCES manager.cpp visibility.cpp features_json.cpp
  PUBLIC smarticles::agents
  PRIVATE nlohmann_json::nlohmann_json)
