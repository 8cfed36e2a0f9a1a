# Boat and shore in two network namespaces joined by a veth pair: the agent and helmtune-ctl
# over UDP with unicast peers, under loss and a cut (about 70 s, as root): label "netns".
helmtune_add_tests(helmtune_netns_tests SOURCES netns_test.cpp LIBS helmtune_test_support)
target_compile_definitions(helmtune_netns_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_CTL="$<TARGET_FILE:helmtune-ctl>")
add_dependencies(helmtune_netns_tests helmtune-agent helmtune-ctl)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/netns_labels.cmake)
