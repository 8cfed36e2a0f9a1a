# ctest script: the label "hil" on every test of helmtune_vessel_hil_tests (the list
# gtest_discover_tests defines).
if(helmtune_vessel_hil_tests_TESTS)
  set_tests_properties(${helmtune_vessel_hil_tests_TESTS} PROPERTIES LABELS hil)
endif()
