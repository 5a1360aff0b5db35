# libFuzzer harnesses (clang only), built with -DSMARTICLES_FUZZ=ON,
# SMARTICLES_SANITIZE=address and the libraries instrumented for coverage
# (-fsanitize=fuzzer-no-link): in build-asan by `scripts/setup --sanitize
# address`, or by scripts/fuzz in a folder of its own.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SMARTICLES_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
endif()

function(smarticles_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_compile_options(${name} PRIVATE ${SMARTICLES_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

smarticles_add_fuzzer(fuzz_loader LIBS smarticles::field)
smarticles_add_fuzzer(fuzz_render LIBS smarticles::engine)
