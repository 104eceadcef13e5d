# pgpc_sample_loop: the sample-clock owner's one real-time loop (SampleClockLoop) over a
# DriveBackend, and the backends: SimulatedDrives (the core plant) and ProtocolDrives (the
# drive protocol over UDP). No DDS: the unit tests run it with a fake clock.
add_library(pgpc_sample_loop STATIC clock.cpp sample_clock_loop.cpp simulated_drives.cpp
  bridge_config.cpp protocol_drives.cpp)
target_include_directories(pgpc_sample_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pgpc_sample_loop PUBLIC pgpc_core pgpc_drive_protocol)
pgpc_warnings(pgpc_sample_loop)

# pgpc_sample_loop_node: the loop's DDS ports (DriveState out, DriveCommand in, FAULT, stats).
if(PGPC_BUILD_DDS)
  add_library(pgpc_sample_loop_node STATIC node_ports.cpp)
  target_link_libraries(pgpc_sample_loop_node PUBLIC pgpc_sample_loop pgpc_node)
  pgpc_warnings(pgpc_sample_loop_node)
endif()
