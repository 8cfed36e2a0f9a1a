# helmtune-log: the desk tool for recorded trials (info, export, recover, report, replay,
# identify). The testable parts are in helmtune_log_core; main.cpp only parses the command line.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

# The identification tables: common/ types in, text out; nothing of DDS or files, so that
# any program with an IdentificationReport can print them.
add_library(helmtune_identification_table STATIC identification_table.cpp)
add_library(helmtune::identification_table ALIAS helmtune_identification_table)
target_include_directories(helmtune_identification_table PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(helmtune_identification_table PUBLIC helmtune::common
                      PRIVATE helmtune::warnings)

add_library(helmtune_log_core STATIC log_core.cpp fields.cpp merge.cpp recover.cpp report.cpp
                                     report_math.cpp report_svg.cpp replay.cpp experiment.cpp
                                     identify.cpp)
add_library(helmtune::log_core ALIAS helmtune_log_core)
target_include_directories(helmtune_log_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(helmtune_log_core PUBLIC helmtune::recording helmtune::describe helmtune::common
                      helmtune::identification_table
                      PRIVATE nlohmann_json::nlohmann_json helmtune::warnings)

add_executable(helmtune-log main.cpp)
target_link_libraries(helmtune-log PRIVATE helmtune::version helmtune::log_core helmtune::network_options CLI11::CLI11
                      helmtune::warnings)
