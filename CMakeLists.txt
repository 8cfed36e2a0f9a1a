cmake_minimum_required(VERSION 3.22)
project(helmtune VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(HELMTUNE_WERROR "Treat compiler warnings as errors" OFF)
option(HELMTUNE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HELMTUNE_BUILD_TESTS "Build the test suite" ON)
option(HELMTUNE_BUILD_BENCH "Build the benchmarks" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Warnings apply to the project's own targets only (generated DDS code is built without them).
add_library(helmtune_warnings INTERFACE)
add_library(helmtune::warnings ALIAS helmtune_warnings)
target_compile_options(helmtune_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast)
if(HELMTUNE_WERROR)
  target_compile_options(helmtune_warnings INTERFACE -Werror)
endif()

if(HELMTUNE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(onboard)
add_subdirectory(ground)

# Installation and the Debian packages (./dev package): helmtune-agent (the agent, its
# systemd unit, the configuration examples) and helmtune-ground (the ground station, ctl, log,
# certs and the simulated vessel process).
include(GNUInstallDirs)
install(TARGETS helmtune-agent RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT agent)
install(TARGETS helmtune-ground helmtune-ctl helmtune-log helmtune-certs helmtune-vessel
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT ground)
install(FILES config/systemd/helmtune-agent.service DESTINATION lib/systemd/system
        COMPONENT agent)
# The configuration examples: the agent's under share/helmtune/agent, the ground side's under
# share/helmtune/ground, so that both packages install on one machine.
install(FILES config/charlie.json config/fastdds_profiles.xml config/README.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/helmtune/agent COMPONENT agent)
install(FILES config/fleet.example.json config/README.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/helmtune/ground COMPONENT ground)
foreach(component agent ground)
  install(FILES config/dds/boat.xml config/dds/shore.xml
          DESTINATION ${CMAKE_INSTALL_DATADIR}/helmtune/${component}/dds COMPONENT ${component})
  install(FILES README.md docs/network.md docs/security.md
          DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/helmtune-${component} COMPONENT ${component})
endforeach()
install(FILES docs/field.md docs/identification.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/helmtune-agent COMPONENT agent)
install(FILES docs/ground.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/helmtune-ground
        COMPONENT ground)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME helmtune)
set(CPACK_PACKAGE_VENDOR "helmtune")
set(CPACK_PACKAGE_CONTACT "helmtune maintainers <maintainers@helmtune.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Self-tuning heading autopilot for small unmanned surface vehicles")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL agent ground)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
# Depends from dpkg-shlibdeps: the Debian packages of the shared libraries the programs use.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_AGENT_PACKAGE_NAME helmtune-agent)
set(CPACK_DEBIAN_AGENT_DESCRIPTION
    "helmtune onboard agent: relay identification, I-PD heading control, DDS telemetry\n"
    " Runs on the boat as a systemd service (helmtune-agent.service, user helmtune).")
set(CPACK_DEBIAN_AGENT_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/config/package/agent/postinst
    ${PROJECT_SOURCE_DIR}/config/package/agent/prerm
    ${PROJECT_SOURCE_DIR}/config/package/agent/postrm)
set(CPACK_DEBIAN_AGENT_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_GROUND_PACKAGE_NAME helmtune-ground)
set(CPACK_DEBIAN_GROUND_DESCRIPTION
    "helmtune ground station, helmtune-ctl, helmtune-log and helmtune-certs\n"
    " The terminal ground station that approves autotuned gains, the command-line client,\n"
    " the recording tools and the fleet keystore for DDS Security.")
include(CPack)

if(HELMTUNE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(HELMTUNE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
