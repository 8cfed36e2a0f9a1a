# ctest script: the labels "serial" and "e2e" on every test of helmtune_field_vehicle_tests.
if(helmtune_field_vehicle_tests_TESTS)
  set_tests_properties(${helmtune_field_vehicle_tests_TESTS} PROPERTIES LABELS "serial;e2e")
endif()
