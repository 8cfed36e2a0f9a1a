# helmtune_common: the paper's method as pure math. Links Eigen and nothing else:
# no clock, no I/O, no DDS, no JSON.
file(GLOB helmtune_common_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(helmtune_common STATIC ${helmtune_common_sources})
target_include_directories(helmtune_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_common PUBLIC Eigen3::Eigen PRIVATE helmtune_warnings)
