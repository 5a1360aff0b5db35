# The drawing and its writers in-process: layers, strokes, shading, pages,
# SVG as XML, PNG chunks and pixels (read back with Cairo; zlib checks the
# CRCs), PDF pages; the public drawing API over them. Well under a second
# in a Release build.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(ZLIB REQUIRED)
smarticles_add_test(render
  SOURCES test_drawing.cpp test_writers.cpp test_public.cpp
  LIBS smarticles::render smarticles::smarticles PkgConfig::TEST_CAIRO ZLIB::ZLIB)
