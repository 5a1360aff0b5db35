find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

add_library(smarticles_render
  drawing.cpp
  writers.cpp)
add_library(smarticles::render ALIAS smarticles_render)
target_include_directories(smarticles_render PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(smarticles_render PUBLIC smarticles::blackboard PRIVATE PkgConfig::CAIRO)
target_compile_options(smarticles_render PRIVATE ${SMARTICLES_WARNINGS})
