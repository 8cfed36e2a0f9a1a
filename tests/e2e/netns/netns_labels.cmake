# ctest script: the labels "netns" and "e2e" on the two-host tests. Each makes namespaces of its own
# (named by its pid), so they may run beside each other and beside the other suites.
if(helmtune_netns_tests_TESTS)
  set_tests_properties(${helmtune_netns_tests_TESTS} PROPERTIES LABELS "netns;e2e" TIMEOUT 120)
endif()
