# tests/onboard/io: helmtune_io. The serial-port tests join two ptys with socat (started by each
# test) and carry the ctest label "serial": ctest -L serial runs them, ctest -LE serial
# leaves them out.
helmtune_add_tests(helmtune_io_tests SOURCES maestro_test.cpp udp_receiver_test.cpp
                   LIBS helmtune::io helmtune::test_support)

find_package(Threads REQUIRED)
helmtune_add_tests(helmtune_io_serial_tests SOURCES serial_port_test.cpp
                   LIBS helmtune::io helmtune::test_support Threads::Threads)
# Runs after the discovered tests are defined, when their names are known.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/serial_labels.cmake)
