find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

smarticles_add_module(render
  SOURCES drawing.cpp writers.cpp
  PUBLIC smarticles::blackboard
  PRIVATE PkgConfig::CAIRO)
