# Drive emulator for the tests on the SMALL robot (tests/deploy/small_hardware.yaml):
# config/hardware/emulator.yaml with the small robot's plant profile. Paths are relative to this
# file.

# Plant profile the drives move: the DAE (1) with rotor inertia, friction, gear backlash and
# quantised, noisy encoders (see that file).
plant: ../../config/plants/with_drives_small.yaml
# UDP endpoint served (--listen ADDR:PORT overrides it). Loopback: the emulator is not meant to
# be reachable from other hosts unless asked to.
listen: 127.0.0.1:47402
# Pose [x, y, phi] the robot rests at when the emulator starts; default (key absent): the
# deployment's trajectory start, where plant_simulator starts as well.
# initial_pose: [0.0, 0.0, 0.0]

# The drives' own watchdog [s]: no valid target frame for this long while a drive is
# operation-enabled -> quick stop (zero torque) on every drive, fault code watchdog_timeout
# latched; enabling again needs a fault reset first. 5 samples at Ts = 0.01 s.
watchdog_timeout: 0.05
# This many invalid datagrams in a row (CRC, magic, version, length) while a drive is enabled
# -> fault link_errors on every drive. 0 switches the check off.
link_error_limit: 10
# A target torque beyond this multiple of the drive's torque limit is a fault
# (over_torque_request); between 1 and this multiple it is clamped to the limit (statusword bit
# 11, internal limit active).
over_torque_ratio: 1.5
# Accept control messages (fault injection at run time). Off unless asked for; when on, a
# control message must carry a MAC under the control key derived from key_file's key
# (components/drive_protocol/README.md, "Session and MAC").
control_messages: false
# The drive link's pre-shared key (64 hex digits, mode 0600, never committed): the bridge's
# key_file must hold the same key. deploy/drive_link_key makes it (deploy/run and the CMake
# configure step call it on first use).
key_file: ../../deploy/keys/drive_link.key

# Fault injection, all off here. Decisions are drawn from seeded generators (runs repeat);
# times are drive time (accepted target frames x Ts), not wall clock.
fault_injection:
  seed: 1                    # of the std::mt19937_64 generators (one per percentage below)
  drop_percent: 0.0          # [%] target frames lost before the drives see them (no answer)
  drop_reply_percent: 0.0    # [%] actual frames lost after the drives ran the sample
  delay_ms: 0.0              # [ms] every actual frame is sent this much later (0..1000)
  corrupt_crc_percent: 0.0   # [%] actual frames sent with a wrong CRC
  # Encoders that stick at drive time `at` [s]: the angle holds, the velocity reads 0; the drive
  # does not notice (the bridge must). Example: [{drive: 1, at: 2.0}]
  freeze_encoder: []
  # Faults raised on drive `drive` at drive time `at` [s]; code one of injected, encoder,
  # following_error, over_torque_request, internal, link_errors, watchdog_timeout (default
  # injected). Example: [{drive: 0, at: 3.0, code: encoder}]
  raise_fault: []
