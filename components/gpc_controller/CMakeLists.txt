# gpc_controller: a DDS component process (thin glue over pgpc_core; see the ports at the top of gpc_controller.cpp).
add_executable(gpc_controller gpc_controller.cpp)
target_link_libraries(gpc_controller PRIVATE pgpc_node)
pgpc_warnings(gpc_controller)
