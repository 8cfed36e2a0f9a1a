# The ground station's replay: the controller, the file loading, the marks and the seeks as
# unit tests, and helmtune-ground --replay / --record end to end in a detached tmux session;
# the DDS adapter and the key mapping.
set(CURSES_NEED_WIDE TRUE)
find_package(Curses REQUIRED)
helmtune_add_tests(helmtune_ground_replay_tests
                   SOURCES replay_test.cpp replayer_test.cpp dds_adapter_test.cpp terminal_test.cpp
                   LIBS helmtune::ground_app helmtune::test_support)
# terminal_test.cpp names the ncurses key codes.
target_include_directories(helmtune_ground_replay_tests PRIVATE ${CURSES_INCLUDE_DIRS})
target_compile_definitions(helmtune_ground_replay_tests PRIVATE
                           HELMTUNE_GROUND="$<TARGET_FILE:helmtune-ground>"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_CTL="$<TARGET_FILE:helmtune-ctl>"
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(helmtune_ground_replay_tests helmtune-ground helmtune-agent helmtune-ctl)
