# Whole programs talking to each other: the agent as a process, the ground station in tmux,
# the field devices, the field link between network namespaces, the packages.
set(HELMTUNE_TEST_LABELS e2e)
add_subdirectory(agent)
# tests/e2e/agent reaches the library through tests/idl/mcap/mcap_ts.hpp until it includes it itself.
target_link_libraries(helmtune_agent_process_tests PRIVATE helmtune::test_support)
add_subdirectory(ground)
add_subdirectory(field_vehicle)
add_subdirectory(netns)
add_subdirectory(package)
