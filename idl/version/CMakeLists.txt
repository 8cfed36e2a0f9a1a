# helmtune_version: helmtune/version.hpp with project(VERSION) and the git revision the
# programs were built from, regenerated at every build (rewritten only when it changes).
set(helmtune_version_dir ${CMAKE_CURRENT_BINARY_DIR}/include/helmtune)
add_custom_target(helmtune_version_header
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DVERSION=${PROJECT_VERSION} -DOUT=${helmtune_version_dir}/version.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/write_version.cmake
  BYPRODUCTS ${helmtune_version_dir}/version.hpp
  COMMENT "helmtune version ${PROJECT_VERSION}"
  VERBATIM)
add_library(helmtune_version INTERFACE)
add_library(helmtune::version ALIAS helmtune_version)
target_include_directories(helmtune_version INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/include)
add_dependencies(helmtune_version helmtune_version_header)
