# tests/onboard/vessel: helmtune-vessel. The vessel behind its devices without a clock
# (helmtune_vessel_tests), and the program as a child process on its ptys and UDP
# (helmtune_vessel_hil_tests, ctest label "hil": ctest -L hil runs them, -LE hil leaves them).
helmtune_add_tests(helmtune_vessel_tests SOURCES hil_vessel_test.cpp
                   LIBS helmtune::vessel_core helmtune::field helmtune::io helmtune::test_support)

helmtune_add_tests(helmtune_vessel_hil_tests SOURCES vessel_process_test.cpp
                   LIBS helmtune::field helmtune::io helmtune::test_support)
target_compile_definitions(helmtune_vessel_hil_tests PRIVATE
                           HELMTUNE_VESSEL="$<TARGET_FILE:helmtune-vessel>"
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(helmtune_vessel_hil_tests helmtune-vessel)
# Runs after the discovered tests are defined, when their names are known.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
             ${CMAKE_CURRENT_SOURCE_DIR}/hil_labels.cmake)
