# The CLI as a subprocess (SMARTICLES_CLI). About 25 s in a Release build on
# 2 cores, most of it the signal and budget runs. zlib inflates the PDF's
# content streams (pdf_check.hpp).
find_package(ZLIB REQUIRED)
smarticles_add_test(cli
  SOURCES test_cli.cpp
  LIBS nlohmann_json::nlohmann_json util ZLIB::ZLIB)
