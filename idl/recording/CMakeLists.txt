# helmtune_recording: the black-box recorder (MCAP files of the DDS messages as CDR), shared by
# the agent and the ground station.
file(READ ${PROJECT_SOURCE_DIR}/idl/helmtune.idl HELMTUNE_IDL_TEXT)
configure_file(idl_text.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/helmtune.idl)

add_library(helmtune_recording STATIC src/recorder.cpp ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp)
add_library(helmtune::recording ALIAS helmtune_recording)
target_include_directories(helmtune_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_recording PUBLIC helmtune::mcap helmtune::transport
                      PRIVATE helmtune::warnings)
