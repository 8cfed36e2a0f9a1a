# Ground station: the view-model against given telemetry and keys, and the command-resend
# protocol (no terminal, no DDS, no clock).
file(GLOB ground_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
helmtune_add_tests(helmtune_ground_tests SOURCES ${ground_test_sources} LIBS helmtune_ground_core)
