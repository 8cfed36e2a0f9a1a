# helmtune_msgs: C++ types generated from helmtune.idl by fastddsgen at build time.
# helmtune_transport (transport/): the small Fast DDS wrapper the programs use.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)

find_program(HELMTUNE_FASTDDSGEN fastddsgen REQUIRED)

set(helmtune_idl ${CMAKE_CURRENT_SOURCE_DIR}/helmtune.idl)
set(helmtune_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
# fastddsgen 2.3.0 with -typeobject writes <name>.{h,cxx}, <name>PubSubTypes.{h,cxx} and
# <name>TypeObject.{h,cxx}.
set(helmtune_generated_sources
    ${helmtune_generated_dir}/helmtune.cxx
    ${helmtune_generated_dir}/helmtunePubSubTypes.cxx
    ${helmtune_generated_dir}/helmtuneTypeObject.cxx)
set(helmtune_generated_headers
    ${helmtune_generated_dir}/helmtune.h
    ${helmtune_generated_dir}/helmtunePubSubTypes.h
    ${helmtune_generated_dir}/helmtuneTypeObject.h)

add_custom_command(
  OUTPUT ${helmtune_generated_sources} ${helmtune_generated_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${helmtune_generated_dir}
  COMMAND ${HELMTUNE_FASTDDSGEN} -typeobject -replace -d ${helmtune_generated_dir} ${helmtune_idl}
  DEPENDS ${helmtune_idl}
  COMMENT "Generating DDS types from helmtune.idl"
  VERBATIM)

add_library(helmtune_msgs STATIC ${helmtune_generated_sources} ${helmtune_generated_headers})
add_library(helmtune::msgs ALIAS helmtune_msgs)
# Generated code: none of the project's warning flags, and SYSTEM so that its headers do not
# trigger warnings (-Werror) in the targets that include them.
target_include_directories(helmtune_msgs SYSTEM PUBLIC ${helmtune_generated_dir})
target_link_libraries(helmtune_msgs PUBLIC fastrtps fastcdr)
set_target_properties(helmtune_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(version)
add_subdirectory(describe)
add_subdirectory(transport)
add_subdirectory(mcap)
add_subdirectory(recording)
