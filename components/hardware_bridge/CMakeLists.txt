# hardware_bridge: the DDS process that stands where plant_simulator stands and talks to the
# robot's drives (or the drive_emulator) over the drive protocol (components/drive_protocol).
add_executable(hardware_bridge hardware_bridge.cpp)
target_link_libraries(hardware_bridge PRIVATE pgpc_sample_loop_node pgpc_run)
pgpc_warnings(hardware_bridge)
