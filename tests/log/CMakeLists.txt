# helmtune-log: info, export, report and replay of a synthetic recording.
helmtune_add_tests(helmtune_log_tests SOURCES log_test.cpp
                   LIBS helmtune_log_core helmtune_recording helmtune_transport helmtune_common
                        helmtune_test_support)
add_dependencies(helmtune_log_tests helmtune-log)
target_compile_definitions(helmtune_log_tests PRIVATE HELMTUNE_LOG="$<TARGET_FILE:helmtune-log>")
