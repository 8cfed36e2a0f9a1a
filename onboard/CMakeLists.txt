add_executable(helmtune-sim sim_main.cpp)
target_link_libraries(helmtune-sim PRIVATE helmtune_common helmtune_warnings)
