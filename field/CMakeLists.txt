smarticles_add_module(field
  SOURCES
    blob_tree.cpp
    model.cpp
    loader.cpp
    field.cpp
    skeleton.cpp
    evaluator.cpp
    detail/primitive_kernel.cpp
    detail/warp_map.cpp
    detail/primitive_bvh.cpp
  PUBLIC glm::glm TBB::tbb spdlog::spdlog
  PRIVATE embree nlohmann_json::nlohmann_json)
target_compile_definitions(smarticles_field PUBLIC GLM_FORCE_XYZW_ONLY)
set_source_files_properties(detail/primitive_bvh.cpp PROPERTIES
  COMPILE_DEFINITIONS "SMARTICLES_EMBREE_DEVICE_CONFIG=\"${SMARTICLES_EMBREE_DEVICE_CONFIG}\"")
