# pgpc_drive_protocol: the wire protocol between the hardware bridge and the drives (or the
# drive emulator): frames, CRC-32, sequence counters, the per-drive state machine, fault codes
# a small UDP socket, the session keys and the MAC (HMAC-SHA256 on OpenSSL's SHA-256) and the
# bridge's no-I/O drive client. C++17, POSIX and libcrypto; no DDS, no Eigen. The protocol:
# README.md.
find_package(OpenSSL REQUIRED)
add_library(pgpc_drive_protocol STATIC
  crc32.cpp
  fault_codes.cpp
  drive_state_machine.cpp
  sequence.cpp
  frames.cpp
  udp_socket.cpp
  drive_client.cpp
  session.cpp)
# Consumers include "drive_protocol/frames.hpp", as the DDS glue is "dds/...".
target_include_directories(pgpc_drive_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pgpc_drive_protocol PUBLIC OpenSSL::Crypto)
set_target_properties(pgpc_drive_protocol PROPERTIES POSITION_INDEPENDENT_CODE ON)
pgpc_warnings(pgpc_drive_protocol)
