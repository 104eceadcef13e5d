# Core: pure C++ and Eigen, no DDS, no I/O in the per-sample path.
add_subdirectory(core)
# The whole loop in one process, no DDS: the reference for the distributed system.
add_subdirectory(offline)
# The drive link (no DDS): the wire protocol library and the drive emulator process.
add_subdirectory(drive_protocol)
add_subdirectory(drive_emulator)

if(PGPC_BUILD_DDS)
  # Topic types (generated from idl/ at build time) and the shared DDS glue.
  add_subdirectory(dds)
  foreach(component trajectory_planner gpc_controller drive_allocator plant_simulator recorder
                    hardware_bridge)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
      add_subdirectory(${component})
    endif()
  endforeach()
endif()
