# helmtune-ground: the ncurses ground station. The view-model (helmtune_ground_core) holds all
# the logic; this directory converts DDS messages, draws the screen, records, replays and runs
# the loop.
# Wide ncurses: in a UTF-8 locale the frames are drawn with Unicode line characters.
set(CURSES_NEED_WIDE TRUE)
find_package(Curses REQUIRED)
find_package(CLI11 REQUIRED)

# helmtune_ground_app: everything but the command line, compiled once for the program and
# the tests. ncurses stays private: no header here includes it.
add_library(helmtune_ground_app STATIC dds_adapter.cpp front_end.cpp replay.cpp replayer.cpp
                                       screen_draw.cpp station.cpp terminal.cpp)
add_library(helmtune::ground_app ALIAS helmtune_ground_app)
target_include_directories(helmtune_ground_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${CURSES_INCLUDE_DIRS})
target_link_libraries(helmtune_ground_app PUBLIC helmtune::ground_core helmtune::describe helmtune::transport
                      helmtune::recording
                      PRIVATE ${CURSES_LIBRARIES} helmtune::warnings)

add_executable(helmtune-ground ground_main.cpp)
target_link_libraries(helmtune-ground PRIVATE helmtune::version helmtune::ground_app helmtune::network_options CLI11::CLI11
                      helmtune::warnings)
