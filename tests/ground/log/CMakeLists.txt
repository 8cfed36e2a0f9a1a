# helmtune-log: info, export, report and replay of a synthetic recording, and info of the
# golden trial (tests/data/) against @mcap/core (log_test.cpp); several files merged, export
# filters and recover of cut files, checked with @mcap/core's indexed reader through
# tests/idl/mcap/ts/check_indexed.mjs (desk_test.cpp).
find_package(nlohmann_json 3.11 REQUIRED)
helmtune_add_tests(helmtune_log_tests SOURCES log_test.cpp desk_test.cpp
                   LIBS helmtune::log_core helmtune::recording helmtune::transport helmtune::common
                        helmtune::test_support nlohmann_json::nlohmann_json)
add_dependencies(helmtune_log_tests helmtune-log)
target_compile_definitions(helmtune_log_tests PRIVATE HELMTUNE_LOG="$<TARGET_FILE:helmtune-log>"
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_MCAP_TS_DIR="${PROJECT_SOURCE_DIR}/tests/idl/mcap/ts")

# helmtune-log identify and export --experiment: the golden experiment CSV in data/, its
# MCAP form, bad inputs, an agent process whose recorded experiment is identified, and the
# golden trial's.
helmtune_add_tests(helmtune_log_identify_tests SOURCES identify_test.cpp
                   LIBS helmtune::log_core helmtune::recording helmtune::transport helmtune::common
                        helmtune::test_support nlohmann_json::nlohmann_json)
add_dependencies(helmtune_log_identify_tests helmtune-log helmtune-agent helmtune-ctl)
target_compile_definitions(helmtune_log_identify_tests PRIVATE
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HELMTUNE_LOG="$<TARGET_FILE:helmtune-log>"
                           HELMTUNE_AGENT="$<TARGET_FILE:helmtune-agent>"
                           HELMTUNE_CTL="$<TARGET_FILE:helmtune-ctl>")

# helmtune-log report: unwrap, ticks, thinning, segments and PSD with exact numbers, and the
# figures of synthetic recordings (a run at 10x speed, five hours under 1 MB per SVG).
helmtune_add_tests(helmtune_log_report_tests SOURCES report_test.cpp
                   LIBS helmtune::log_core helmtune::recording helmtune::common helmtune::test_support)
