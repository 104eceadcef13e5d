# Hardware bridge settings: `hardware_bridge --deploy deploy/hardware.yaml --config THIS_FILE`.
# The bridge talks to the robot's drive controller over the drive protocol
# (components/drive_protocol/README.md, UDP). The robot (drive count, gear ratios, torque
# limits), Ts and command_timeout come from the deployment file; the drives must agree with the
# robot description at the handshake or the bridge refuses to start. Strict: unknown keys are
# errors. Units: SI.

# UDP endpoint of the drive controller (ADDR:PORT, IPv4). The drive_emulator listens on
# 127.0.0.1:47402 by default; for a real drive controller put its address here.
drives: 127.0.0.1:47402
# The bridge's own UDP endpoint; port 0: any free port. 0.0.0.0 reaches a controller on
# another host as well as on loopback.
local: 0.0.0.0:0
# [s] No valid actual frame from the drives for this long -> FAULT; DriveState is then
# published with valid = false (never stale data marked fresh). 5 samples at Ts = 0.01 s.
link_timeout: 0.05
# [s] Identity reply after the identity request, and every drive in operation-enabled after
# the enable commands, within this; else exit 1 naming what was missing.
handshake_timeout: 2.0
# This many invalid datagrams in a row from the drives (CRC, header, size) -> FAULT as a lost
# link. 0 switches the check off.
max_consecutive_link_errors: 10
# Relative tolerance when the handshake compares gear ratios, torque limits and Ts with the
# robot description and the deployment file.
ratio_tolerance: 1.0e-9
# The drive link's pre-shared key (64 hex digits, mode 0600, never committed; the emulator's or
# drive controller's key_file must hold the same key): every frame carries a MAC under a
# session key derived from it (components/drive_protocol/README.md, "Session and MAC").
# deploy/drive_link_key makes it (deploy/run and the CMake configure step call it on first use).
key_file: ../../deploy/keys/drive_link.key
