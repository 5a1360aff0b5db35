add_library(smarticles_field
  blob_tree.cpp
  model.cpp
  loader.cpp
  field.cpp
  evaluator.cpp
  detail/primitive_kernel.cpp
  detail/warp_map.cpp
  detail/primitive_bvh.cpp)
add_library(smarticles::field ALIAS smarticles_field)
target_include_directories(smarticles_field PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smarticles_field
  PUBLIC glm::glm TBB::tbb spdlog::spdlog
  PRIVATE embree nlohmann_json::nlohmann_json)
target_compile_options(smarticles_field PRIVATE ${SMARTICLES_WARNINGS})
target_compile_definitions(smarticles_field PUBLIC GLM_FORCE_XYZW_ONLY)
set_source_files_properties(detail/primitive_bvh.cpp PROPERTIES
  COMPILE_DEFINITIONS "SMARTICLES_EMBREE_DEVICE_CONFIG=\"${SMARTICLES_EMBREE_DEVICE_CONFIG}\"")
