# ThreadSanitizer self-checks, built only for SMARTICLES_SANITIZE=thread:
#   tsan_canary  a deliberate data race in a tbb::parallel_for body; it must be
#                reported (the test passes when the program fails), which
#                proves TSan is live in this build.
#   tsan_clean   correct parallel_for, parallel_reduce and concurrent_hash_map
#                use; it must run with no report, which proves the oneTBB it
#                runs against is instrumented (no false positives from TBB).
if(NOT SMARTICLES_SANITIZE STREQUAL "thread")
  return()
endif()

foreach(name IN ITEMS tsan_canary tsan_clean)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE TBB::tbb)
  target_compile_options(${name} PRIVATE ${SMARTICLES_WARNINGS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${SMARTICLES_TEST_ENV}")
endforeach()

# The library the tests link against, to check at run time that the same one
# is loaded (and not the uninstrumented system copy).
target_compile_definitions(tsan_clean PRIVATE
  SMARTICLES_TBB_LIBRARY="$<TARGET_FILE:TBB::tbb>")
set_tests_properties(tsan_canary PROPERTIES WILL_FAIL TRUE)
