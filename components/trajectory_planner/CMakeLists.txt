# trajectory_planner: a DDS component process (thin glue over pgpc_core; see the ports at the top of trajectory_planner.cpp).
add_executable(trajectory_planner trajectory_planner.cpp)
target_link_libraries(trajectory_planner PRIVATE pgpc_node)
pgpc_warnings(trajectory_planner)
