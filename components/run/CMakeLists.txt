# pgpc_run: what every process of a run shares, without DDS: the run's set-up from a parsed
# deployment (run_setup), the run log with log.csv and summary.json (run_log), what the run was
# (run_info), percentiles of step times and the stats files (stats_json), realtime hygiene
# (realtime: SCHED_FIFO, memory locked on fault, the loop thread pinned).
add_library(pgpc_run STATIC run_setup.cpp run_info.cpp run_log.cpp percentiles.cpp stats_json.cpp
            realtime.cpp)
# Consumers include "run/run_log.hpp", as core's headers are "robot/...".
target_include_directories(pgpc_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pgpc_run PUBLIC pgpc_core)
pgpc_warnings(pgpc_run)
