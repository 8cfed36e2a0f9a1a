# One executable for every onboard test file (tests/onboard/agent/*_test.cpp).
set(helmtune_onboard_test_sources
    command_gate_test.cpp
    config_test.cpp
    gains_store_test.cpp
    limits_test.cpp
    supervisor_test.cpp
    tuning_worker_test.cpp
    vehicle_io_test.cpp)
helmtune_add_tests(helmtune_onboard_tests SOURCES ${helmtune_onboard_test_sources}
                   LIBS helmtune::agent_core)
target_compile_definitions(helmtune_onboard_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
