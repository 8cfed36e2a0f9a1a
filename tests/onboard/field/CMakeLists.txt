# One executable for every field test file (tests/onboard/field/*_test.cpp).
set(helmtune_field_test_sources
    nmea_format_test.cpp
    nmea_test.cpp)
helmtune_add_tests(helmtune_field_tests SOURCES ${helmtune_field_test_sources}
                   LIBS helmtune::field)
