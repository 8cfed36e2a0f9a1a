# tests/onboard/gpsd: helmtune_gpsd against gpsd daemons that the tests start on ptys they feed.
# Every test carries the ctest label "gpsd": ctest -L gpsd runs them, ctest -LE gpsd leaves
# them out.
find_package(Threads REQUIRED)
helmtune_add_tests(helmtune_gpsd_tests SOURCES gpsd_test.cpp
                   LIBS helmtune::gpsd helmtune::test_support Threads::Threads)
# Runs after the discovered tests are defined, when their names are known.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/gpsd_labels.cmake)
