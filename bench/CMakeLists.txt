add_executable(bench_closed_loop closed_loop_bench.cpp)
target_link_libraries(bench_closed_loop PRIVATE helmtune::common benchmark::benchmark helmtune::warnings)

# Starts helmtune-agent as a child process: a plain program, not a Google Benchmark.
add_executable(agent_bench agent_bench.cpp)
target_link_libraries(agent_bench PRIVATE helmtune::transport helmtune::warnings)
target_compile_definitions(agent_bench PRIVATE HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>")
add_dependencies(agent_bench helmtune-agent)

add_executable(bench_recording recording_bench.cpp)
target_link_libraries(bench_recording PRIVATE helmtune::mcap helmtune::transport benchmark::benchmark
                      helmtune::warnings)

add_executable(bench_gains_store gains_store_bench.cpp)
target_link_libraries(bench_gains_store PRIVATE helmtune::agent_core benchmark::benchmark
                      helmtune::warnings)

add_executable(bench_identification identification_bench.cpp)
target_link_libraries(bench_identification PRIVATE helmtune::common benchmark::benchmark
                      helmtune::warnings)

# The Monte Carlo study of the identification methods (docs/identification.md).
add_executable(helmtune-study study_main.cpp)
target_link_libraries(helmtune-study PRIVATE helmtune::common helmtune::warnings)

add_executable(bench_prediction prediction_bench.cpp)
target_link_libraries(bench_prediction PRIVATE helmtune::common benchmark::benchmark
                      helmtune::warnings)

# The ground station with 16 vehicles: its view-model and drawing in process, and
# helmtune-ground itself in a tmux pane in front of 16 publishers.
set(CURSES_NEED_WIDE TRUE)
find_package(Curses REQUIRED)
add_executable(bench_ground_fleet ground_fleet_bench.cpp)
target_include_directories(bench_ground_fleet PRIVATE ${CURSES_INCLUDE_DIRS})
target_link_libraries(bench_ground_fleet PRIVATE helmtune::ground_app ${CURSES_LIBRARIES}
                      benchmark::benchmark helmtune::warnings)
target_compile_definitions(bench_ground_fleet PRIVATE
                           HELMTUNE_GROUND="$<TARGET_FILE:helmtune-ground>")
add_dependencies(bench_ground_fleet helmtune-ground)

# The latency cost of DDS Security: raw Fast DDS and the transport, each with and without it,
# on a keystore it makes with helmtune-certs. A plain program, not a Google Benchmark.
add_executable(bench_security security_bench.cpp)
target_link_libraries(bench_security PRIVATE helmtune::transport helmtune::warnings)
target_compile_definitions(bench_security PRIVATE
                           HELMTUNE_CERTS="$<TARGET_FILE:helmtune-certs>")
add_dependencies(bench_security helmtune-certs)

# helmtune-ground --replay on a five-hour recording written with the Recorder: first frame,
# full decoding and seeks. A plain program, not a Google Benchmark.
add_executable(bench_replay replay_bench.cpp)
target_link_libraries(bench_replay PRIVATE helmtune::ground_app helmtune::warnings)
