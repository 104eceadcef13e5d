# plant_simulator: a DDS component process (thin glue over pgpc_core; see the ports at the top of plant_simulator.cpp).
add_executable(plant_simulator plant_simulator.cpp)
target_link_libraries(plant_simulator PRIVATE pgpc_sample_loop_node pgpc_run)
pgpc_warnings(plant_simulator)
