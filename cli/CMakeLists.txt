add_executable(smarticles main.cpp model_input.cpp info_command.cpp mesh_command.cpp render_command.cpp)
target_link_libraries(smarticles PRIVATE smarticles::engine smarticles::render CLI11::CLI11)
target_compile_options(smarticles PRIVATE ${SMARTICLES_WARNINGS})
target_compile_definitions(smarticles PRIVATE SMARTICLES_VERSION="${PROJECT_VERSION}")
