# One executable for every onboard test file (tests/onboard/*_test.cpp).
file(GLOB helmtune_onboard_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
helmtune_add_tests(helmtune_onboard_tests SOURCES ${helmtune_onboard_test_sources}
                   LIBS helmtune_agent_core)
target_compile_definitions(helmtune_onboard_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
