# Degenerate geometry, concurrent runs and stopping through the whole system.
smarticles_add_test(reliability
  SOURCES test_degenerate.cpp test_concurrency.cpp test_stop.cpp
  LIBS smarticles::engine)
# A hang is a failure, not a stuck CI run.
set_tests_properties(reliability PROPERTIES TIMEOUT 900)
