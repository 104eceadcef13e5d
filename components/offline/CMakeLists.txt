# pgpc_offline: the whole closed loop in one process, in lockstep, no DDS (over pgpc_run's
# set-up and run log), and gpc_offline, its command line.
add_library(pgpc_offline STATIC offline_loop.cpp)
target_include_directories(pgpc_offline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pgpc_offline PUBLIC pgpc_run pgpc_core)
pgpc_warnings(pgpc_offline)

add_executable(gpc_offline gpc_offline.cpp)
target_link_libraries(gpc_offline PRIVATE pgpc_offline)
pgpc_warnings(gpc_offline)
