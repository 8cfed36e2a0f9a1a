# helmtune-ground end to end: the agent and the ground station as separate processes, the
# station in a detached tmux session driven by send-keys and read with capture-pane. The fleet
# test runs three agents in front of one station and reads them with helmtune-ctl.
find_package(nlohmann_json 3.11 REQUIRED)
helmtune_add_tests(helmtune_ground_e2e_tests SOURCES ground_tmux_test.cpp ground_fleet_test.cpp
                   LIBS helmtune::test_support helmtune::transport nlohmann_json::nlohmann_json)
target_compile_definitions(helmtune_ground_e2e_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_GROUND="$<TARGET_FILE:helmtune-ground>"
                           HELMTUNE_CTL="$<TARGET_FILE:helmtune-ctl>")
add_dependencies(helmtune_ground_e2e_tests helmtune-agent helmtune-ground helmtune-ctl)
