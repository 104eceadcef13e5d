# drive_allocator: a DDS component process (thin glue over pgpc_core; see the ports at the top of drive_allocator.cpp).
add_executable(drive_allocator drive_allocator.cpp)
target_link_libraries(drive_allocator PRIVATE pgpc_node)
pgpc_warnings(drive_allocator)
