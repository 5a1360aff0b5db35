include(Catch)

add_library(smarticles_test_main STATIC util/catch_main.cpp)
target_link_libraries(smarticles_test_main PUBLIC Catch2::Catch2)
target_include_directories(smarticles_test_main PUBLIC ${PROJECT_SOURCE_DIR})

# One test executable per module; ctest runs each as one test.
function(smarticles_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(test_${name} ${T_SOURCES})
  target_link_libraries(test_${name} PRIVATE smarticles_test_main ${T_LIBS})
  target_compile_options(test_${name} PRIVATE ${SMARTICLES_WARNINGS})
  target_compile_definitions(test_${name} PRIVATE
    SMARTICLES_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SMARTICLES_CLI="$<TARGET_FILE:smarticles>")
  add_dependencies(test_${name} smarticles)  # tests run the CLI too
  add_test(NAME ${name} COMMAND test_${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${SMARTICLES_TEST_ENV}")
endfunction()

add_subdirectory(field)
add_subdirectory(blackboard)
add_subdirectory(agents)
add_subdirectory(engine)
add_subdirectory(render)
add_subdirectory(cli)
add_subdirectory(reliability)
add_subdirectory(style)
add_subdirectory(tools)
# libFuzzer harnesses (scripts/fuzz builds them with clang in build-fuzz).
option(SMARTICLES_FUZZ "Build the libFuzzer harnesses (clang)" OFF)
if(SMARTICLES_FUZZ)
  add_subdirectory(fuzz)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sanitizer/CMakeLists.txt)
  add_subdirectory(sanitizer)
endif()
