smarticles_add_module(engine
  SOURCES manager.cpp task_list.cpp batch.cpp commit.cpp line_linking.cpp primitive_seeds.cpp crease_seeds.cpp visibility.cpp features_json.cpp illustration.cpp shading.cpp
  PUBLIC smarticles::agents
  PRIVATE nlohmann_json::nlohmann_json)
