# ctest script: the label "serial" on every test of helmtune_io_serial_tests (the list
# gtest_discover_tests defines).
if(helmtune_io_serial_tests_TESTS)
  set_tests_properties(${helmtune_io_serial_tests_TESTS} PROPERTIES LABELS serial)
endif()
