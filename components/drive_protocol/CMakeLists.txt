# pgpc_drive_protocol: the wire protocol between the hardware bridge and the drives (or the
# drive emulator): frames, CRC-32, sequence counters, the per-drive state machine, fault codes
# and a small UDP socket. Plain C++17 and POSIX; no DDS, no Eigen. The protocol: README.md.
add_library(pgpc_drive_protocol STATIC
  crc32.cpp
  fault_codes.cpp
  drive_state_machine.cpp
  sequence.cpp
  frames.cpp
  udp_socket.cpp
  drive_client.cpp)
# Consumers include "drive_protocol/frames.hpp", as the DDS glue is "dds/...".
target_include_directories(pgpc_drive_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
set_target_properties(pgpc_drive_protocol PROPERTIES POSITION_INDEPENDENT_CODE ON)
pgpc_warnings(pgpc_drive_protocol)
