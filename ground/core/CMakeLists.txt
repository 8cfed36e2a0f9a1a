# helmtune_ground_core: the ground station's pure view-model. No ncurses, no DDS, no clock.
set(helmtune_ground_core_sources
    src/command_resender.cpp
    src/view_model.cpp)
add_library(helmtune_ground_core STATIC ${helmtune_ground_core_sources})
add_library(helmtune::ground_core ALIAS helmtune_ground_core)
target_include_directories(helmtune_ground_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_ground_core PRIVATE helmtune::common helmtune::warnings)
