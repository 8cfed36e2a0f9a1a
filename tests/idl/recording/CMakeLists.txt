helmtune_add_tests(helmtune_recording_tests SOURCES recorder_test.cpp LIBS helmtune::recording)
