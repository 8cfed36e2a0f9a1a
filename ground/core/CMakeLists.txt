# helmtune_ground_core: the ground station's pure view-model. No ncurses, no DDS, no clock.
file(GLOB helmtune_ground_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(helmtune_ground_core STATIC ${helmtune_ground_core_sources})
target_include_directories(helmtune_ground_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_ground_core PRIVATE helmtune_common helmtune_warnings)
