file(GLOB common_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
helmtune_add_tests(helmtune_common_tests SOURCES ${common_test_sources} LIBS helmtune_common)
