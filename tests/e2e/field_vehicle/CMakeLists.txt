# tests/e2e/field_vehicle: the agent's field devices (NMEA stream, Maestro rudder) and the field
# vehicle's config, on socat pty pairs started by each test (ctest label "serial").
find_package(Threads REQUIRED)
helmtune_add_tests(helmtune_field_vehicle_tests SOURCES field_devices_test.cpp
                   LIBS helmtune::agent_core helmtune::io helmtune::field helmtune::test_support
                        Threads::Threads)
target_compile_definitions(helmtune_field_vehicle_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/serial_labels.cmake)
