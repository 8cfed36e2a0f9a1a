# Boat and shore in two network namespaces joined by a veth pair: the agent and helmtune-ctl
# over UDP with unicast peers, under loss and a cut, an approval under loss, a cut during an
# experiment and the ground station in the shore namespace (about 4 minutes, as root):
# label "netns".
find_package(nlohmann_json 3.11 REQUIRED)
helmtune_add_tests(helmtune_netns_tests
                   SOURCES netns_fixture.cpp netns_test.cpp netns_field_test.cpp
                   LIBS helmtune::test_support nlohmann_json::nlohmann_json)
target_compile_definitions(helmtune_netns_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_CTL="$<TARGET_FILE:helmtune-ctl>"
                           HELMTUNE_GROUND="$<TARGET_FILE:helmtune-ground>"
                           HELMTUNE_CERTS="$<TARGET_FILE:helmtune-certs>")
add_dependencies(helmtune_netns_tests helmtune-agent helmtune-ctl helmtune-ground helmtune-certs)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/netns_labels.cmake)
