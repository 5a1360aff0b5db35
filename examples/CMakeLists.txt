# The embedding examples. Built here as part of smarticles' own build, or on
# their own against an installed package:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/install/prefix
#   cmake --build build-examples && ctest --test-dir build-examples
# Each example is run by ctest and its result checked.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.20)
  project(smarticles_examples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  find_package(smarticles 0.1 REQUIRED)
  enable_testing()
  set(SMARTICLES_WARNINGS -Wall -Wextra -Wpedantic)
  set(examples_run_tests ON)
  set(SMARTICLES_TEST_ENV "")
  message(STATUS "smarticles ${smarticles_VERSION} from ${smarticles_DIR}")
else()
  set(examples_run_tests ${SMARTICLES_BUILD_TESTS})
endif()

foreach(example embed build_model concurrent cancel)
  add_executable(example_${example} ${example}.cpp)
  target_link_libraries(example_${example} PRIVATE smarticles::smarticles)
  target_compile_options(example_${example} PRIVATE ${SMARTICLES_WARNINGS})
endforeach()

if(examples_run_tests)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/out)
  file(MAKE_DIRECTORY ${out})
  # The two spheres have exactly one crease, a closed circle, and an outline
  # of two silhouette arcs, one per sphere, that end where they meet it.
  add_test(NAME example_embed COMMAND example_embed ${out}/two_spheres.svg ${out}/two_spheres.json)
  set_tests_properties(example_embed PROPERTIES
    PASS_REGULAR_EXPRESSION "crease: 1 traced, 1 closed\nsilhouette: 2 traced, 0 closed\nprogress: forward only, ended at 100 %\n")

  # The snowman's three spheres meet in two circles; the bad radius is
  # refused with its path in the tree. The SVG written is checked on its own.
  add_test(NAME example_build_model COMMAND example_build_model ${out}/snowman.svg)
  set_tests_properties(example_build_model PROPERTIES
    FIXTURES_SETUP snowman_svg
    PASS_REGULAR_EXPRESSION "refused: root.children\\[2\\].radius: expected a positive number, got -1.0 \\(path root.children\\[2\\].radius\\)\nsnowman: 3 primitives, labels: base body head\ncrease: 2 traced, 2 closed\n")
  add_test(NAME example_build_model_svg
    COMMAND ${CMAKE_COMMAND} -DSVG=${out}/snowman.svg -DWIDTH=600 -DHEIGHT=600
            "-DNONEMPTY=7-hidden;2-creases;1-silhouettes"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_svg.cmake)
  set_tests_properties(example_build_model_svg PROPERTIES FIXTURES_REQUIRED snowman_svg)

  # Chains of 1 to 4 spheres: k - 1 creases each, and every run reports the
  # same lines and counts alone and among the others.
  add_test(NAME example_concurrent COMMAND example_concurrent ${out})
  set_tests_properties(example_concurrent PROPERTIES
    PASS_REGULAR_EXPRESSION "chain_1: 0 creases, [0-9]+ lines, the same lines and counts alone and concurrently\nchain_2: 1 creases, [0-9]+ lines, the same lines and counts alone and concurrently\nchain_3: 2 creases, [0-9]+ lines, the same lines and counts alone and concurrently\nchain_4: 3 creases, [0-9]+ lines, the same lines and counts alone and concurrently\n")

  # Each way of stopping a run gives a partial result with its reason.
  add_test(NAME example_cancel COMMAND example_cancel)
  set_tests_properties(example_cancel PROPERTIES
    PASS_REGULAR_EXPRESSION "stopped by the line callback: partial \\(stopped\\).*\n  line callback called 1 time\\(s\\)\nstopped by max_evals: partial \\(max_evals\\).*\nstopped by time_limit: partial \\(time_limit\\).*\nstopped by the flag: partial \\(stopped\\).*\nall stops behaved\n")

  set_property(TEST example_embed example_build_model example_build_model_svg example_concurrent example_cancel
    PROPERTY ENVIRONMENT "${SMARTICLES_TEST_ENV}")
endif()

# A behaviour registered from outside the library through the public
# behaviour interface (smarticles/behaviour.hpp): path following on a plane
# through a sphere, which must close into the circle the plane cuts out.
add_executable(example_custom_behaviour custom_behaviour.cpp)
target_link_libraries(example_custom_behaviour PRIVATE smarticles::smarticles)
target_compile_options(example_custom_behaviour PRIVATE ${SMARTICLES_WARNINGS})
if(examples_run_tests)
  add_test(NAME example_custom_behaviour COMMAND example_custom_behaviour)
  set_tests_properties(example_custom_behaviour PROPERTIES ENVIRONMENT "${SMARTICLES_TEST_ENV}"
    PASS_REGULAR_EXPRESSION "plane_path: [0-9]+ points, closed, [^\n]*\nplane_path: 1 path\\(s\\), [0-9]+ field evaluations\n")
endif()
