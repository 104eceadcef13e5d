# pgpc_loop: run-time set-up from a deployment file, the run log and the offline loop.
add_library(pgpc_loop STATIC loop_setup.cpp run_log.cpp offline_loop.cpp)
target_include_directories(pgpc_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pgpc_loop PUBLIC pgpc_core)
pgpc_warnings(pgpc_loop)

add_executable(gpc_offline gpc_offline.cpp)
target_link_libraries(gpc_offline PRIVATE pgpc_loop)
pgpc_warnings(gpc_offline)
