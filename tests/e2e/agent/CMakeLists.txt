# The agent as a separate process on loopback DDS, driven by a test client.
find_package(nlohmann_json 3.11 REQUIRED)
helmtune_add_tests(helmtune_agent_process_tests
                   SOURCES agent_process_test.cpp agent_recording_test.cpp agent_safety_test.cpp
                           agent_service_test.cpp
                   LIBS helmtune::transport helmtune::mcap helmtune::test_support
                        nlohmann_json::nlohmann_json)
target_compile_definitions(helmtune_agent_process_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_MCAP_TS_DIR="${PROJECT_SOURCE_DIR}/tests/idl/mcap/ts"
                           HELMTUNE_LOG="$<TARGET_FILE:helmtune-log>"
                           HELMTUNE_CTL="$<TARGET_FILE:helmtune-ctl>")
target_include_directories(helmtune_agent_process_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/idl/mcap)
add_dependencies(helmtune_agent_process_tests helmtune-agent helmtune-log helmtune-ctl)

# The field chain against helmtune-vessel, in real time (about three minutes): label "hil".
helmtune_add_tests(helmtune_hil_trial_tests SOURCES hil_trial_test.cpp
                   LIBS helmtune::transport helmtune::mcap helmtune::test_support helmtune::io
                        nlohmann_json::nlohmann_json)
target_compile_definitions(helmtune_hil_trial_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_VESSEL="$<TARGET_FILE:helmtune-vessel>")
target_include_directories(helmtune_hil_trial_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/idl/mcap)
add_dependencies(helmtune_hil_trial_tests helmtune-agent helmtune-vessel)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/hil_labels.cmake)

# The agent's network configuration keys and options (no DDS, no process).
helmtune_add_tests(helmtune_agent_dds_config_tests SOURCES dds_config_test.cpp
                   LIBS helmtune::agent_core nlohmann_json::nlohmann_json)
target_compile_definitions(helmtune_agent_dds_config_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# DDS Security end to end: a keystore from helmtune-certs, the agent with its vehicle
# identity, an authorised station beside unauthenticated, posing and read-only ones.
helmtune_add_tests(helmtune_agent_security_tests SOURCES agent_security_test.cpp
                   LIBS helmtune::transport helmtune::mcap helmtune::test_support
                        nlohmann_json::nlohmann_json)
target_compile_definitions(helmtune_agent_security_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_CERTS="$<TARGET_FILE:helmtune-certs>")
target_include_directories(helmtune_agent_security_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/idl/mcap)
add_dependencies(helmtune_agent_security_tests helmtune-agent helmtune-certs)
