# Ground station: the view-model against given telemetry and keys, and the command-resend
# protocol (no terminal, no DDS, no clock).
set(ground_test_sources
    command_resender_test.cpp
    view_model_test.cpp)
helmtune_add_tests(helmtune_ground_tests SOURCES ${ground_test_sources} LIBS helmtune::ground_core)
