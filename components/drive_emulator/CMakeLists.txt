# drive_emulator: a separate process that stands in for the drive electronics. The core
# (pgpc_drive_emulator: config, DriveEmulator, EmulatorServer) is a library so that tests can
# run it in a thread or feed it frames directly; main.cpp is the command line around it.
add_library(pgpc_drive_emulator STATIC
  emulator_config.cpp
  drive_emulator.cpp
  emulator_server.cpp
  log.cpp)
target_include_directories(pgpc_drive_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pgpc_drive_emulator PUBLIC pgpc_drive_protocol pgpc_core)
pgpc_warnings(pgpc_drive_emulator)

add_executable(drive_emulator main.cpp)
target_link_libraries(drive_emulator PRIVATE pgpc_drive_emulator)
pgpc_warnings(drive_emulator)
