# smarticles::smarticles: the public API (include/smarticles/), compiled
# here so that the modules' headers stay internal.
add_library(smarticles_api model.cpp node.cpp run.cpp convert.cpp drawing.cpp features.cpp error.cpp behaviour.cpp style.cpp)
add_library(smarticles::smarticles ALIAS smarticles_api)
set_target_properties(smarticles_api PROPERTIES OUTPUT_NAME smarticles EXPORT_NAME smarticles)
target_include_directories(smarticles_api
  PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_features(smarticles_api PUBLIC cxx_std_20)
target_link_libraries(smarticles_api
  PUBLIC TBB::tbb
  PRIVATE smarticles::engine smarticles::render smarticles::style nlohmann_json::nlohmann_json)
target_compile_options(smarticles_api PRIVATE ${SMARTICLES_WARNINGS})

if(SMARTICLES_BUILD_TESTS)
  # The public API through its installed headers only.
  add_executable(test_api tests/test_api.cpp tests/test_behaviour.cpp)
  # pdf_check.hpp (tests/cli) reads PDFs back; it needs zlib, not the library's internals.
  find_package(ZLIB REQUIRED)
  target_link_libraries(test_api PRIVATE smarticles::smarticles smarticles_test_main nlohmann_json::nlohmann_json ZLIB::ZLIB)
  target_include_directories(test_api PRIVATE ${PROJECT_SOURCE_DIR}/tests/cli)
  target_compile_options(test_api PRIVATE ${SMARTICLES_WARNINGS})
  target_compile_definitions(test_api PRIVATE SMARTICLES_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME api COMMAND test_api)
  set_tests_properties(api PROPERTIES ENVIRONMENT "${SMARTICLES_TEST_ENV}")
endif()
