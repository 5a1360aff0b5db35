cmake_minimum_required(VERSION 3.20)
project(smarticles VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Multithreaded smarticle engine for pen-and-ink rendering of BlobTree implicit surfaces")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SMARTICLES_BUILD_TESTS "Build the Catch2 test suite" ON)
option(SMARTICLES_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(SMARTICLES_BUILD_EXAMPLES "Build the embedding examples" ON)
set(SMARTICLES_SANITIZE "" CACHE STRING "Sanitizer build: empty, 'address' (ASan+UBSan) or 'thread' (TSan)")
# Extra configuration string for rtcNewDevice (e.g. "verbose=1"). Not
# "threads=N": Embree then limits the whole process's oneTBB to N threads.
set(SMARTICLES_EMBREE_DEVICE_CONFIG "" CACHE STRING "Embree device configuration string")
set(SMARTICLES_TEST_ENV "" CACHE STRING "ctest ENVIRONMENT entries (a ;-list) for every test")

# Sanitizer reports need file and line, not full debug information, and the
# sanitizers' own advice is -O1: both (after the build type's -O2 -g, so they
# win) keep the sanitizer builds' compile and link times down, at -O1 about
# half of -O2's.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(smarticles_line_info -O1 -gline-tables-only)
else()
  set(smarticles_line_info -O1 -g1)
endif()
if(SMARTICLES_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer ${smarticles_line_info})
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
elseif(SMARTICLES_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer ${smarticles_line_info})
  add_link_options(-fsanitize=thread)
elseif(NOT SMARTICLES_SANITIZE STREQUAL "")
  message(FATAL_ERROR "SMARTICLES_SANITIZE must be empty, 'address' or 'thread', not '${SMARTICLES_SANITIZE}'")
endif()

find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(embree 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# Warnings for our own targets only.
set(SMARTICLES_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)

# smarticles_add_module(NAME SOURCES ... PUBLIC ... PRIVATE ...): the library
# smarticles_NAME with alias smarticles::NAME, headers from the repository root.
function(smarticles_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(smarticles_${name} ${M_SOURCES})
  add_library(smarticles::${name} ALIAS smarticles_${name})
  target_include_directories(smarticles_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  target_link_libraries(smarticles_${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE})
  target_compile_options(smarticles_${name} PRIVATE ${SMARTICLES_WARNINGS})
endfunction()

include(GNUInstallDirs)
if(SMARTICLES_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  enable_testing()  # before the folders that add tests
endif()

add_subdirectory(field)
add_subdirectory(blackboard)
add_subdirectory(agents)
add_subdirectory(engine)
add_subdirectory(render)
add_subdirectory(style)
add_subdirectory(cli)

# <smarticles/version.hpp>, generated from the project's version.
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/smarticles/version.hpp @ONLY)
# smarticles::smarticles: the public API for embedders (include/smarticles/),
# compiled in api/ over the modules.
add_subdirectory(api)

# --- Package: install rules, the exported targets, the CMake config and
# version files and smarticles.pc. The libraries are static: the installed
# config finds every dependency they link (cmake/smarticlesConfig.cmake.in).
# The modules, each after those it links: a new module library goes here,
# or the export fails for the targets that link it.
set(SMARTICLES_MODULES field blackboard agents engine render style)
foreach(m IN LISTS SMARTICLES_MODULES)
  set_target_properties(smarticles_${m} PROPERTIES EXPORT_NAME ${m})
endforeach()
list(TRANSFORM SMARTICLES_MODULES PREPEND smarticles_ OUTPUT_VARIABLE smarticles_module_targets)
set(SMARTICLES_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/smarticles)

install(TARGETS smarticles_api ${smarticles_module_targets} EXPORT smarticlesTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS smarticles RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/smarticles ${PROJECT_BINARY_DIR}/include/smarticles
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(EXPORT smarticlesTargets NAMESPACE smarticles:: DESTINATION ${SMARTICLES_CMAKE_DIR})
# The same targets for a consumer configured against this build folder.
export(EXPORT smarticlesTargets NAMESPACE smarticles:: FILE ${PROJECT_BINARY_DIR}/smarticlesTargets.cmake)

include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/smarticlesConfig.cmake.in
  ${PROJECT_BINARY_DIR}/smarticlesConfig.cmake INSTALL_DESTINATION ${SMARTICLES_CMAKE_DIR})
# 0.x: a minor version may break the API, so only the same minor matches.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/smarticlesConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/smarticlesConfig.cmake ${PROJECT_BINARY_DIR}/smarticlesConfigVersion.cmake
  DESTINATION ${SMARTICLES_CMAKE_DIR})

# smarticles.pc finds the prefix from its own place, so that it is right
# whatever --prefix the install was given.
file(RELATIVE_PATH SMARTICLES_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
# Static libraries in link order: each before the modules it uses.
set(smarticles_pc_modules ${SMARTICLES_MODULES})
list(REVERSE smarticles_pc_modules)
list(TRANSFORM smarticles_pc_modules PREPEND -lsmarticles_)
list(JOIN smarticles_pc_modules " " SMARTICLES_PC_MODULE_LIBS)
configure_file(cmake/smarticles.pc.in ${PROJECT_BINARY_DIR}/smarticles.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/smarticles.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

install(FILES LICENSE README.md CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/smarticles/models)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

if(SMARTICLES_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# --- Documentation: the API reference from the public headers (target
# `docs`, build/docs/api/html/index.html), and tests that the docs stand
# alone and that the JSON Schemas agree with the loader.
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  configure_file(docs/Doxyfile.in ${PROJECT_BINARY_DIR}/Doxyfile @ONLY)
  file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/docs/api)
  add_custom_target(docs COMMAND Doxygen::doxygen ${PROJECT_BINARY_DIR}/Doxyfile
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} COMMENT "API reference (Doxygen)" VERBATIM)
endif()

if(SMARTICLES_BUILD_TESTS)
  # Debian's python3 with python3-jsonschema (scripts/setup installs both).
  find_program(SMARTICLES_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
  set(docs_out ${PROJECT_BINARY_DIR}/docs-tests)
  file(MAKE_DIRECTORY ${docs_out})
  add_test(NAME docs_links
    COMMAND ${SMARTICLES_DEBIAN_PYTHON} ${PROJECT_SOURCE_DIR}/docs/tools/check_docs.py ${PROJECT_SOURCE_DIR})
  # features.json from the CLI and from the public API, then every bundled
  # model, both features files and the bad models against the schemas and
  # the loader (`smarticles info`).
  add_test(NAME schema_features_cli
    COMMAND smarticles render ${PROJECT_SOURCE_DIR}/models/pear.json -o ${docs_out}/pear.svg
            --features ${docs_out}/pear.json)
  set(schema_features ${docs_out}/pear.json)
  set(schema_fixtures schema_features_cli)
  if(SMARTICLES_BUILD_EXAMPLES)
    add_test(NAME schema_features_api COMMAND example_embed ${docs_out}/two_spheres.svg ${docs_out}/two_spheres.json)
    list(APPEND schema_features ${docs_out}/two_spheres.json)
    list(APPEND schema_fixtures schema_features_api)
  endif()
  set_tests_properties(${schema_fixtures} PROPERTIES FIXTURES_SETUP features_files)
  add_test(NAME schema
    COMMAND ${SMARTICLES_DEBIAN_PYTHON} ${PROJECT_SOURCE_DIR}/docs/tools/check_schemas.py
            --models ${PROJECT_SOURCE_DIR}/models --features ${schema_features} --loader $<TARGET_FILE:smarticles> info)
  set_tests_properties(schema PROPERTIES FIXTURES_REQUIRED features_files)
  set_tests_properties(docs_links schema ${schema_fixtures} PROPERTIES ENVIRONMENT "${SMARTICLES_TEST_ENV}")
  if(DOXYGEN_FOUND)
    # Every public declaration documented: Doxygen fails on any warning.
    add_test(NAME api_reference COMMAND Doxygen::doxygen ${PROJECT_BINARY_DIR}/Doxyfile
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
endif()

if(SMARTICLES_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(SMARTICLES_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
