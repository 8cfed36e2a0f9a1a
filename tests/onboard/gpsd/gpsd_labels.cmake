# ctest script: the label "gpsd" on every test of helmtune_gpsd_tests (the list
# gtest_discover_tests defines).
if(helmtune_gpsd_tests_TESTS)
  set_tests_properties(${helmtune_gpsd_tests_TESTS} PROPERTIES LABELS gpsd)
endif()
