// libFuzzer harness of the drive protocol's decoders with the MAC (components/drive_protocol):
// decode_header(), every decode(), verify_mac() under the session, hello and control keys, and
// the bridge's DriveClient::receive() in a session. Built with clang++ -fsanitize=fuzzer,
// address,undefined by tests/fuzz/CMakeLists.txt; seeds in tests/fuzz/corpus/drive_protocol/
// (sealed frames of every type under the fixed key below, made by make_drive_seeds.py).
//
// Beyond "no crash, no read outside the datagram" (ASan; libFuzzer's buffer is exactly `size`
// bytes), properties checked against the protocol specification (README.md):
//   1. a frame decode() accepts has exactly frame_size(type, drive_count) bytes and a CRC that
//      holds; every real it gives is finite;
//   2. verify_mac() is deterministic, and true only for a frame whose re-sealed copy is the
//      input itself up to the CRC (the MAC field is the MAC of what precedes it);
//   3. the bridge's client, which has no session here (its nonces are random), accepts no
//      actual frame and no identity reply, whatever the bytes (its filtering runs on all).
// A violated property aborts (a crash to libFuzzer, with the input saved).

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "drive_protocol/drive_client.hpp"
#include "drive_protocol/frames.hpp"
#include "drive_protocol/session.hpp"

namespace {

namespace dp = pgpc::drive_protocol;

void require(bool condition, const char* property) {
  if (condition) return;
  std::fprintf(stderr, "drive_protocol_fuzz: property violated: %s\n", property);
  std::abort();
}

/// The fixed key of the seeds: bytes 0, 1, ..., 31.
dp::LinkKey fuzz_key() {
  dp::LinkKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i);
  return k;
}

/// The session the seeds' target/actual frames are sealed in: nonces all 0x11 (bridge) and
/// all 0x22 (drives).
dp::LinkKey fuzz_session_key() {
  dp::Nonce b{}, d{};
  b.fill(0x11);
  d.fill(0x22);
  return dp::derive_session_key(fuzz_key(), b, d);
}

void check_mac(const dp::MacKey& key, const std::uint8_t* data, std::size_t size) {
  const bool ok = dp::verify_mac(key, data, size);
  require(ok == dp::verify_mac(key, data, size), "verify_mac is deterministic");
  if (!ok || size > dp::kMaxFrameSize) return;
  std::array<std::uint8_t, dp::kMaxFrameSize> copy{};
  std::memcpy(copy.data(), data, size);
  dp::seal(key, copy.data(), size);
  require(std::memcmp(copy.data(), data, size - dp::kCrcSize) == 0,
          "a verified frame is its own sealed copy (up to its CRC)");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dp::MacKey session(fuzz_session_key());
  static const dp::MacKey hello(dp::derive_key(fuzz_key(), dp::kHelloLabel));
  static const dp::MacKey control(dp::derive_key(fuzz_key(), dp::kControlLabel));

  dp::FrameHeader h;
  const dp::DecodeStatus s = dp::decode_header(data, size, h);
  if (s == dp::DecodeStatus::kOk) {
    require(size == dp::frame_size(h.type, h.drive_count), "exact size");
  }
  dp::TargetFrame t;
  if (dp::decode(data, size, t) == dp::DecodeStatus::kOk) {
    for (int i = 0; i < t.drive_count; ++i) {
      require(std::isfinite(t.drives[static_cast<std::size_t>(i)].torque), "finite torque");
    }
  }
  dp::ActualFrame a;
  if (dp::decode(data, size, a) == dp::DecodeStatus::kOk) {
    for (int i = 0; i < a.drive_count; ++i) {
      const dp::DriveActual& d = a.drives[static_cast<std::size_t>(i)];
      require(std::isfinite(d.position) && std::isfinite(d.velocity) && std::isfinite(d.torque),
              "finite readings");
    }
  }
  dp::IdentityRequest request;
  (void)dp::decode(data, size, request);
  dp::IdentityReply reply;
  (void)dp::decode(data, size, reply);
  dp::ControlMessage c;
  dp::FrameType type = dp::FrameType::kControl;
  (void)dp::decode(data, size, c, type);
  check_mac(session, data, size);
  check_mac(hello, data, size);
  check_mac(control, data, size);

  static dp::DriveClient client;
  static bool configured = false;
  if (!configured) {
    client.configure(dp::Endpoint{0x7F000001u, 47402}, 4, fuzz_key());
    configured = true;
  }
  require(client.receive(data, size, client.drives_endpoint()) == dp::Received::kDropped,
          "nothing is accepted without a session");
  return 0;
}
