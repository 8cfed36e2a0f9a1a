set(common_test_sources
    analysis_test.cpp
    closed_loop_test.cpp
    controller_test.cpp
    identification_test.cpp
    prediction_test.cpp
    refined_identification_test.cpp
    refusal_test.cpp
    validation_test.cpp
    vessel_monitor_test.cpp)
helmtune_add_tests(helmtune_common_tests SOURCES ${common_test_sources} LIBS helmtune::common)
