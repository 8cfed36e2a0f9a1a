# helmtune_common: the paper's method as pure math. Links Eigen and nothing else:
# no clock, no I/O, no DDS, no JSON.
set(helmtune_common_sources
    src/analysis.cpp
    src/autopilot.cpp
    src/design.cpp
    src/estimators.cpp
    src/experiment_record.cpp
    src/heading_controller.cpp
    src/identification.cpp
    src/oscillation_monitor.cpp
    src/prediction.cpp
    src/refined_identification.cpp
    src/relay.cpp
    src/trial.cpp
    src/tuning.cpp
    src/validation.cpp
    src/vessel_sim.cpp
    src/yaw_model.cpp)
add_library(helmtune_common STATIC ${helmtune_common_sources})
add_library(helmtune::common ALIAS helmtune_common)
target_include_directories(helmtune_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_common PUBLIC Eigen3::Eigen PRIVATE helmtune::warnings)
