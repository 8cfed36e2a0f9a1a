# helmtune-ground: the ncurses ground station. The view-model (helmtune_ground_core) holds all
# the logic; this directory converts DDS messages, draws the screen, records, replays and runs
# the loop.
# Wide ncurses: in a UTF-8 locale the frames are drawn with Unicode line characters.
set(CURSES_NEED_WIDE TRUE)
find_package(Curses REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

add_executable(helmtune-ground ground_main.cpp dds_adapter.cpp replay.cpp screen_draw.cpp)
target_include_directories(helmtune-ground PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CURSES_INCLUDE_DIRS})
target_link_libraries(helmtune-ground PRIVATE helmtune_ground_core helmtune_transport
                      helmtune_recording ${CURSES_LIBRARIES} CLI11::CLI11
                      nlohmann_json::nlohmann_json helmtune_warnings)
