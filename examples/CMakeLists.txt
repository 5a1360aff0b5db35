add_executable(example_embed embed.cpp)
target_link_libraries(example_embed PRIVATE smarticles::smarticles)
target_compile_options(example_embed PRIVATE ${SMARTICLES_WARNINGS})
if(SMARTICLES_BUILD_TESTS)
  # The two spheres have exactly one crease, a closed circle, and an outline
  # of two silhouette arcs, one per sphere, that end where they meet it.
  add_test(NAME example_embed COMMAND example_embed)
  set_tests_properties(example_embed PROPERTIES
    ENVIRONMENT "${SMARTICLES_TEST_ENV}"
    PASS_REGULAR_EXPRESSION "crease: 1 traced, 1 closed\nsilhouette: 2 traced, 0 closed\n")
endif()

# A behaviour registered from outside the library: path following on a plane
# through a sphere, which must close into the circle the plane cuts out.
add_executable(example_custom_behaviour custom_behaviour.cpp)
target_link_libraries(example_custom_behaviour PRIVATE smarticles::smarticles)
target_compile_options(example_custom_behaviour PRIVATE ${SMARTICLES_WARNINGS})
if(SMARTICLES_BUILD_TESTS)
  add_test(NAME example_custom_behaviour COMMAND example_custom_behaviour)
  set_tests_properties(example_custom_behaviour PROPERTIES ENVIRONMENT "${SMARTICLES_TEST_ENV}")
endif()
