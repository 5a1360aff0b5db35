# The project's Python tools, with Debian's python3 (standard library only).
find_program(SMARTICLES_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

# scripts/outline-quality on synthetic features files with known answers
# (about 5 s: a dozen runs of the tool).
add_test(NAME tools_outline_quality
  COMMAND ${SMARTICLES_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_outline_quality.py ${PROJECT_SOURCE_DIR})

# The generated models in models/ are what scripts/make-models writes
# (about 1 s): a model edited by hand, or a generator changed without
# running it, fails here.
add_test(NAME tools_make_models
  COMMAND ${SMARTICLES_DEBIAN_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/make-models --check)

set_tests_properties(tools_outline_quality tools_make_models PROPERTIES ENVIRONMENT "${SMARTICLES_TEST_ENV}")
