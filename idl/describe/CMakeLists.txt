# helmtune_describe: the one field-by-field description of the messages (header only).
add_library(helmtune_describe INTERFACE)
add_library(helmtune::describe ALIAS helmtune_describe)
target_include_directories(helmtune_describe INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_describe INTERFACE helmtune::msgs)
