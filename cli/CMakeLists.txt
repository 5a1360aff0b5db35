add_executable(smarticles
  main.cpp terminal.cpp numbers.cpp interrupt.cpp output_files.cpp resources.cpp
  model_input.cpp info_command.cpp mesh_command.cpp render_command.cpp)
target_link_libraries(smarticles PRIVATE smarticles::engine smarticles::render smarticles::style CLI11::CLI11)
target_compile_options(smarticles PRIVATE ${SMARTICLES_WARNINGS})
target_compile_definitions(smarticles PRIVATE SMARTICLES_VERSION="${PROJECT_VERSION}")

# Bash completion of the commands, flags and file names
# (docs/cli.md; bash-completion loads it by the command's name).
include(GNUInstallDirs)
install(FILES smarticles.bash
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME smarticles)
