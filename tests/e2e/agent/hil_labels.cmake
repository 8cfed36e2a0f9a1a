# ctest script: the labels "hil" and "e2e" on the real-time trial against helmtune-vessel.
if(helmtune_hil_trial_tests_TESTS)
  set_tests_properties(${helmtune_hil_trial_tests_TESTS} PROPERTIES LABELS "hil;e2e" TIMEOUT 400)
endif()
