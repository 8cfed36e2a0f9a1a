# Fuzz targets for the parsers of untrusted input: the agent configuration, commands from the
# link (through the supervisor on the simulated vessel), MCAP files and NMEA sentences. Each
# fuzz_<name>.cpp defines LLVMFuzzerTestOneInput; corpus/<name>/ holds its seed inputs.
#
# Normal build: fuzz_<name>_replay runs the target over its committed corpus (replay_main.cpp)
# as the ctest FuzzCorpus.<name> (label fuzz), which fails on fewer than 3 seed files.
# HELMTUNE_FUZZ=ON (clang only): the libFuzzer executables fuzz_<name> instead, with the
# libraries they reach instrumented for coverage, ASan and UBSan (./dev fuzz runs them).
# No target creates a DDS participant: the command target links the generated message types,
# not the transport.
option(HELMTUNE_FUZZ "Build the libFuzzer targets (clang only)" OFF)

set(helmtune_fuzz_corpus_dir ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

# The libraries each target links.
set(helmtune_fuzz_config_libs helmtune::agent_core)
set(helmtune_fuzz_command_libs helmtune::agent_core helmtune::msgs helmtune::describe
                               helmtune::transport_address)
set(helmtune_fuzz_mcap_libs helmtune::mcap)
set(helmtune_fuzz_nmea_libs helmtune::field)
# The command target compiles the agent's adapter between DDS messages and commands.
set(helmtune_fuzz_command_sources ${PROJECT_SOURCE_DIR}/onboard/dds_adapter.cpp)

if(HELMTUNE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HELMTUNE_FUZZ needs clang (libFuzzer); configure with CC=clang "
                        "CXX=clang++, got ${CMAKE_CXX_COMPILER_ID}")
  endif()
  set(helmtune_fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all
                               -fno-omit-frame-pointer)
  # Coverage and sanitizers in the code under test, not only in the fuzz sources.
  foreach(lib helmtune_common helmtune_agent_core helmtune_field helmtune_mcap helmtune_msgs
              helmtune_io helmtune_gpsd)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${helmtune_fuzz_sanitizers})
  endforeach()
  # Clang 14 in C++20 finds Fast CDR 1.0's comparisons of Endianness ambiguous (Cdr.h); the
  # generated sources are the only ones that include it.
  set_target_properties(helmtune_msgs PROPERTIES CXX_STANDARD 17)
endif()

foreach(name config command mcap nmea)
  if(HELMTUNE_FUZZ)
    set(exe fuzz_${name})
    add_executable(${exe} fuzz_${name}.cpp ${helmtune_fuzz_${name}_sources})
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer ${helmtune_fuzz_sanitizers})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer ${helmtune_fuzz_sanitizers})
  else()
    set(exe fuzz_${name}_replay)
    add_executable(${exe} fuzz_${name}.cpp replay_main.cpp ${helmtune_fuzz_${name}_sources})
    add_test(NAME FuzzCorpus.${name}
             COMMAND ${exe} --min-files 3 ${helmtune_fuzz_corpus_dir}/${name})
    set_tests_properties(FuzzCorpus.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
  target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR}/onboard)
  target_link_libraries(${exe} PRIVATE ${helmtune_fuzz_${name}_libs} helmtune::warnings)
endforeach()

# The MCAP seed (corpus/mcap/helmtune_small.mcap) as the project's writer makes it; run once
# by hand to regenerate: fuzz_mcap_seed <file>.
if(NOT HELMTUNE_FUZZ)
  add_executable(fuzz_mcap_seed mcap_seed_main.cpp)
  target_link_libraries(fuzz_mcap_seed PRIVATE helmtune::mcap helmtune::warnings)
endif()
