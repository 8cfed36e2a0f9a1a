# helmtune-log: the desk tool for recorded trials (info, export, report, replay). The testable
# parts are in helmtune_log_core; main.cpp only parses the command line.
find_package(CLI11 REQUIRED)

add_library(helmtune_log_core STATIC log_core.cpp fields.cpp report.cpp replay.cpp)
target_include_directories(helmtune_log_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(helmtune_log_core PUBLIC helmtune_recording helmtune_common
                      PRIVATE helmtune_warnings)

add_executable(helmtune-log main.cpp)
target_link_libraries(helmtune-log PRIVATE helmtune_log_core CLI11::CLI11 helmtune_warnings)
