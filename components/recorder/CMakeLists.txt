# recorder: a DDS component process (thin glue over pgpc_core; see the ports at the top of recorder.cpp).
add_executable(recorder recorder.cpp sample_table.cpp mcap_recording.cpp)
target_link_libraries(recorder PRIVATE pgpc_node pgpc_run pgpc_mcap pgpc_mcap_schemas)
pgpc_warnings(recorder)
