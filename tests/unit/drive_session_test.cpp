// The drive link's session and MAC (components/drive_protocol/session.hpp, README.md "Session
// and MAC"): HMAC-SHA256 against OpenSSL's HMAC() and RFC 4231, the key file, and the attacks
// of issue 13 against the emulator and client cores on the test's own clock (no sockets): a
// foreign identity request, replayed and forged frames (valid CRC), control messages. Each
// attack is reported as attempts / applied / crashed / lost (RecordProperty and stdout).

#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <sys/stat.h>

#include <fstream>
#include <functional>
#include <iterator>

#include "drive_link_support.hpp"
#include "loop/bridge_config.hpp"

namespace pgpc {
namespace {

namespace dp = drive_protocol;
namespace cw = dp::controlword;
using dp::DriveState;
using emulator::DropReason;
using namespace pgpc::test_link;

std::string hex_of(const std::uint8_t* d, std::size_t n) {
  std::string s;
  char b[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", d[i]);
    s += b;
  }
  return s;
}

/// attempts: attack datagrams sent; applied: those the drives acted on (a sample run, a state
/// change, a session switch); crashed: 1 if the core stopped answering the bridge; lost: the
/// bridge's own frames that went unanswered while under attack.
void report(const char* name, int attempts, int applied, int crashed, int lost) {
  ::testing::Test::RecordProperty(std::string(name) + "_attempts", attempts);
  ::testing::Test::RecordProperty(std::string(name) + "_applied", applied);
  ::testing::Test::RecordProperty(std::string(name) + "_crashed", crashed);
  ::testing::Test::RecordProperty(std::string(name) + "_lost", lost);
  std::printf("[ attack   ] %s: attempts %d, applied %d, crashed %d, lost %d\n", name, attempts,
              applied, crashed, lost);
}

TEST(DriveSessionMac, MacKeyIsHmacSha256AsOpenSslAndRfc4231Compute) {
  // RFC 4231 test case 1 (key 0x0b x 20, zero-padded as HMAC pads a short key) and 2 ("Jefe").
  dp::LinkKey k1{};
  for (int i = 0; i < 20; ++i) k1[static_cast<std::size_t>(i)] = 0x0b;
  const std::string d1 = "Hi There";
  const dp::Digest h1 =
      dp::MacKey(k1).compute(reinterpret_cast<const std::uint8_t*>(d1.data()), d1.size());
  EXPECT_EQ(hex_of(h1.data(), h1.size()),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  dp::LinkKey k2{};
  std::memcpy(k2.data(), "Jefe", 4);
  const std::string d2 = "what do ya want for nothing?";
  const dp::Digest h2 =
      dp::MacKey(k2).compute(reinterpret_cast<const std::uint8_t*>(d2.data()), d2.size());
  EXPECT_EQ(hex_of(h2.data(), h2.size()),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  // Random keys and lengths against OpenSSL's one-shot HMAC().
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 50; ++trial) {
    dp::LinkKey key{};
    for (auto& b : key) b = static_cast<std::uint8_t>(rng());
    std::vector<std::uint8_t> data(rng() % 400);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    unsigned char ref[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), data.data(), data.size(), ref,
         &len);
    ASSERT_EQ(len, 32u);
    const dp::Digest mine = dp::MacKey(key).compute(data.data(), data.size());
    EXPECT_EQ(std::memcmp(mine.data(), ref, 32), 0) << trial;
  }
}

TEST(DriveSessionMac, SessionKeysDependOnBothNoncesAndTheKey) {
  dp::LinkKey psk{};
  psk[0] = 1;
  dp::Nonce a{}, b{};
  b[15] = 1;
  EXPECT_NE(dp::derive_session_key(psk, a, b), dp::derive_session_key(psk, b, a));
  EXPECT_NE(dp::derive_session_key(psk, a, b), dp::derive_session_key(psk, a, a));
  dp::LinkKey other = psk;
  other[31] = 1;
  EXPECT_NE(dp::derive_session_key(psk, a, b), dp::derive_session_key(other, a, b));
  EXPECT_NE(dp::derive_key(psk, dp::kHelloLabel), dp::derive_key(psk, dp::kControlLabel));
  dp::Nonce n1{}, n2{};
  ASSERT_TRUE(dp::make_nonce(n1));
  ASSERT_TRUE(dp::make_nonce(n2));
  EXPECT_NE(n1, n2);
}

TEST(DriveSessionMac, SealedFrameVerifiesAndAnyChangeWithAFreshCrcDoesNot) {
  dp::LinkKey psk{};
  psk[3] = 7;
  const dp::MacKey key(psk);
  std::mt19937_64 rng(5);
  Buffer b{};
  const std::size_t n = dp::encode(random_target(rng, 4), b.data(), b.size());
  EXPECT_FALSE(dp::verify_mac(key, b.data(), n));  // unsealed: MAC zero
  dp::seal(key, b.data(), n);
  ASSERT_TRUE(dp::verify_mac(key, b.data(), n));
  dp::TargetFrame f;
  ASSERT_EQ(dp::decode(b.data(), n, f), DecodeStatus::kOk);  // the CRC is right after sealing
  for (std::size_t byte = 0; byte + dp::kCrcSize < n; ++byte) {
    Buffer c = b;
    c[byte] ^= 0x01u;
    reseal(c.data(), n);  // a forger who knows the CRC but not the key
    EXPECT_FALSE(dp::verify_mac(key, c.data(), n)) << byte;
  }
  dp::LinkKey wrong = psk;
  wrong[0] ^= 0x80u;
  EXPECT_FALSE(dp::verify_mac(dp::MacKey(wrong), b.data(), n));
}

TEST(DriveSessionMac, FramesSealedByAnIndependentEncoderVerifyAndDecode) {
  // tests/fuzz/make_drive_seeds.py builds them from the specification's tables with python's
  // hmac and zlib: the fuzzer's key (0..31) and session (nonces 0x11.., 0x22..).
  dp::LinkKey psk{};
  for (std::size_t i = 0; i < psk.size(); ++i) psk[i] = static_cast<std::uint8_t>(i);
  dp::Nonce nb{}, nd{};
  nb.fill(0x11);
  nd.fill(0x22);
  const dp::MacKey session(dp::derive_session_key(psk, nb, nd));
  const dp::MacKey hello(dp::derive_key(psk, dp::kHelloLabel));
  const dp::MacKey control(dp::derive_key(psk, dp::kControlLabel));
  const auto read = [](const std::string& name) {
    std::ifstream in(source_path("tests/fuzz/corpus/drive_protocol/" + name), std::ios::binary);
    return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
  };
  const std::vector<std::uint8_t> target = read("target.bin");
  dp::TargetFrame t;
  ASSERT_EQ(dp::decode(target.data(), target.size(), t), DecodeStatus::kOk);
  EXPECT_EQ(t.drives[2].torque, 0.5);
  EXPECT_TRUE(dp::verify_mac(session, target.data(), target.size()));
  EXPECT_FALSE(dp::verify_mac(hello, target.data(), target.size()));
  const std::vector<std::uint8_t> request = read("identity_request.bin");
  dp::IdentityRequest r;
  ASSERT_EQ(dp::decode(request.data(), request.size(), r), DecodeStatus::kOk);
  EXPECT_TRUE(dp::verify_mac(hello, request.data(), request.size()));
  const std::vector<std::uint8_t> reply = read("identity_reply.bin");
  dp::IdentityReply id;
  ASSERT_EQ(dp::decode(reply.data(), reply.size(), id), DecodeStatus::kOk);
  EXPECT_EQ(id.nonce, nd);
  EXPECT_TRUE(dp::verify_mac(session, reply.data(), reply.size()));
  const std::vector<std::uint8_t> c = read("control.bin");
  EXPECT_TRUE(dp::verify_mac(control, c.data(), c.size()));
}

TEST(DriveSessionKeyFile, GoodKeyLoadsAndBadFilesAreRefusedWithTheReason) {
  const std::string dir = ::testing::TempDir();
  const std::string good = dir + "/drive_link_good.key";
  const auto write = [](const std::string& file, const std::string& text, mode_t mode) {
    std::FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(text.c_str(), f);
    std::fclose(f);
    ::chmod(file.c_str(), mode);
  };
  const std::string hex64(64, 'a');
  write(good, hex64 + "\n", 0600);
  EXPECT_EQ(dp::load_link_key(good)[0], 0xAA);
  const auto refused = [](const std::string& file, const std::string& why) {
    try {
      dp::load_link_key(file);
      ADD_FAILURE() << file << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  };
  const std::string open = dir + "/drive_link_open.key";
  write(open, hex64, 0644);
  refused(open, "permissions 0644");
  refused(open, "chmod 600");
  const std::string shortkey = dir + "/drive_link_short.key";
  write(shortkey, "abcd\n", 0600);
  refused(shortkey, "64 hexadecimal digits");
  const std::string junk = dir + "/drive_link_junk.key";
  write(junk, std::string(63, 'a') + "g", 0600);
  refused(junk, "not a hexadecimal digit");
  const std::string zero = dir + "/drive_link_zero.key";
  write(zero, std::string(64, '0'), 0600);
  refused(zero, "all-zero");
  refused(dir + "/drive_link_missing.key", "deploy/drive_link_key");
  const std::string big = dir + "/drive_link_big.key";
  write(big, std::string(100000, 'a'), 0600);
  refused(big, "too large");
  refused(dir, "a directory");
  for (const auto& f : {good, open, shortkey, junk, zero, big}) std::remove(f.c_str());
}

TEST(DriveSessionKeyFile, BridgeAndEmulatorConfigsNameTheKeyFileAndRefuseAnOpenOne) {
  const std::string dir = ::testing::TempDir();
  const std::string key = dir + "/drive_link_cfg.key";
  {
    std::FILE* f = std::fopen(key.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs((std::string(64, 'b') + "\n").c_str(), f);
    std::fclose(f);
  }
  ::chmod(key.c_str(), 0600);
  const std::string bridge = dir + "/drive_link_bridge.yaml";
  const std::string emu = dir + "/drive_link_emulator.yaml";
  const auto write = [](const std::string& file, const std::string& text) {
    std::FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(text.c_str(), f);
    std::fclose(f);
  };
  write(bridge, "key_file: drive_link_cfg.key\n");  // relative to the config file
  write(emu, "key_file: drive_link_cfg.key\n");
  EXPECT_EQ(loop::load_bridge_config(bridge).key[0], 0xBB);
  EXPECT_NE(emulator::load_emulator_config(emu).key_file.find("/drive_link_cfg.key"),
            std::string::npos);
  ::chmod(key.c_str(), 0640);
  for (const auto& load : {std::function<void()>([&] { loop::load_bridge_config(bridge); }),
                           std::function<void()>([&] { emulator::load_emulator_config(emu); })}) {
    try {
      load();
      ADD_FAILURE() << "a group-readable key was accepted";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("key_file"), std::string::npos) << what;
      EXPECT_NE(what.find("permissions 0640"), std::string::npos) << what;
    }
  }
  std::remove(key.c_str());
  std::remove(bridge.c_str());
  std::remove(emu.c_str());
}

// --- The attacks of issue 13 against the cores (no sockets) ------------------------------

constexpr dp::Endpoint kAttacker{0x7F000001u, 47111};

class DriveSessionAttack : public DriveEmulatorCore {
 protected:
  /// The bridge in control: identified, enabled, a few cycles run.
  void start(TestBridge& bridge) {
    dp::IdentityReply id;
    ASSERT_TRUE(bridge.identify(id));
    bridge.enable_all();
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(bridge.cycle(cw::kEnableOperation, 0.1));
  }
  /// The bridge keeps control: n more cycles all answered with every drive enabled; returns
  /// the unanswered ones.
  int lost_cycles(emulator::DriveEmulator& e, TestBridge& bridge, int n) {
    int lost = 0;
    for (int k = 0; k < n; ++k) {
      dp::ActualFrame a;
      if (!bridge.cycle(cw::kEnableOperation, 0.1, &a) ||
          a.drives[0].state != DriveState::kOperationEnabled) {
        ++lost;
      }
    }
    EXPECT_EQ(e.session_peer(), dp::Endpoint({0x7F000001u, 47098}));
    return lost;
  }
};

TEST_F(DriveSessionAttack, ForeignIdentityRequestsNeitherStopTheDrivesNorDisplaceTheBridge) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  start(bridge);
  Buffer out{}, frame{};
  int attempts = 0, applied = 0, lost = 0;
  const auto attack = [&](const std::uint8_t* data, std::size_t n) {
    ++attempts;
    const std::uint64_t samples = e.plant().sample();
    e.handle(data, n, kAttacker, bridge.now_ns, out.data(), out.size());
    if (e.plant().sample() != samples || e.drive(0).state() != DriveState::kOperationEnabled ||
        e.session_peer() != dp::Endpoint({0x7F000001u, 47098})) {
      ++applied;
    }
    lost += lost_cycles(e, bridge, 2);
  };
  // 1. The old protocol's way: an unsealed request (CRC right, no MAC).
  dp::IdentityRequest request{7, {}};
  std::size_t n = dp::encode(request, frame.data(), frame.size());
  attack(frame.data(), n);
  // 2. Sealed with the hello key of another key.
  dp::LinkKey wrong = TestBridge::key;
  wrong[5] ^= 0x40u;
  dp::seal(dp::MacKey(dp::derive_key(wrong, dp::kHelloLabel)), frame.data(), n);
  attack(frame.data(), n);
  EXPECT_EQ(e.stats().count(DropReason::kBadMac), 2u);
  // 3. The bridge's own request, replayed: the drives answer it (a proposal), and nothing else.
  TestBridge spy(e, kAttacker);
  dp::IdentityReply id;
  ASSERT_TRUE(spy.identify(id));  // a genuine sealed request, as a replay would be
  ++attempts;
  // 4. 500 more with random nonces and MACs (valid CRC), from foreign senders.
  std::mt19937_64 rng(4231);
  for (int i = 0; i < 500; ++i) {
    dp::IdentityRequest r{static_cast<std::uint32_t>(rng()), {}};
    for (auto& b : r.nonce) b = static_cast<std::uint8_t>(rng());
    n = dp::encode(r, frame.data(), frame.size());
    for (std::size_t b = 0; b < dp::kMacSize; ++b) {
      frame[n - dp::kTrailerSize + b] = static_cast<std::uint8_t>(rng());
    }
    reseal(frame.data(), n);
    ++attempts;
    const std::uint64_t samples = e.plant().sample();
    e.handle(frame.data(), n, {0x7F000001u, static_cast<std::uint16_t>(40000 + i)}, bridge.now_ns,
             out.data(), out.size());
    if (e.plant().sample() != samples || e.has_pending_session() == false) ++applied;
  }
  EXPECT_EQ(e.stats().count(DropReason::kBadMac), 502u);
  lost += lost_cycles(e, bridge, 5);
  if (e.stats().session_restart_stops != 0) ++applied;
  EXPECT_EQ(e.stats().session_restart_stops, 0u);
  EXPECT_EQ(e.stats().sessions, 1u);
  EXPECT_EQ(applied, 0);
  EXPECT_EQ(lost, 0);
  report("foreign_identity_request", attempts, applied, 0, lost);
}

TEST_F(DriveSessionAttack, ReplayedAndForgedTargetFramesAreDroppedAndCounted) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  start(bridge);
  const Buffer captured = bridge.frame_bytes();  // the last target frame, sealed
  const std::size_t n = bridge.last_size();
  Buffer out{};
  int attempts = 0, applied = 0;
  const auto send = [&](const std::uint8_t* data, const dp::Endpoint& from) {
    ++attempts;
    const std::uint64_t samples = e.plant().sample();
    const emulator::Outgoing o = e.handle(data, n, from, bridge.now_ns, out.data(), out.size());
    if (o.size > 0 || e.plant().sample() != samples) ++applied;
  };
  // Replays from the bridge's own address (as if spoofed) and from a foreign one.
  send(captured.data(), {0x7F000001u, 47098});
  send(captured.data(), kAttacker);
  int lost = lost_cycles(e, bridge, 3);
  send(captured.data(), {0x7F000001u, 47098});  // now older than the last accepted
  EXPECT_EQ(e.stats().count(DropReason::kDuplicate), 1u);
  EXPECT_EQ(e.stats().count(DropReason::kOutOfSequence), 1u);
  EXPECT_EQ(e.stats().count(DropReason::kForeignPeer), 1u);
  // Forgeries with a valid CRC: 1.9 N m on every drive, a new sequence number, MAC unknown.
  Buffer forged = captured;
  dp::TargetFrame f;
  ASSERT_EQ(dp::decode(forged.data(), n, f), DecodeStatus::kOk);
  f.sequence += 1000;
  for (int i = 0; i < f.drive_count; ++i) f.drives[static_cast<std::size_t>(i)].torque = 1.9;
  ASSERT_EQ(dp::encode(f, forged.data(), forged.size()), n);
  send(forged.data(), {0x7F000001u, 47098});  // MAC zero, CRC right
  dp::LinkKey wrong = TestBridge::key;
  wrong[0] ^= 1u;
  dp::seal(dp::MacKey(wrong), forged.data(), n);  // a MAC under a wrong key, CRC right
  send(forged.data(), {0x7F000001u, 47098});
  EXPECT_EQ(e.stats().count(DropReason::kBadMac), 2u);
  lost += lost_cycles(e, bridge, 3);
  // 1,000 more: random MACs on forged frames (valid CRC), and replays of every frame the bridge
  // sent so far, from its own address, interleaved with its cycles.
  std::mt19937_64 rng(1913);
  std::vector<Buffer> sent;
  for (int round = 0; round < 500; ++round) {
    f.sequence = static_cast<std::uint32_t>(rng());
    for (int i = 0; i < f.drive_count; ++i) f.drives[static_cast<std::size_t>(i)].torque = 1.9;
    ASSERT_EQ(dp::encode(f, forged.data(), forged.size()), n);
    for (std::size_t b = 0; b < dp::kMacSize; ++b) {
      forged[n - dp::kTrailerSize + b] = static_cast<std::uint8_t>(rng());
    }
    reseal(forged.data(), n);
    send(forged.data(), {0x7F000001u, 47098});
    if (round % 50 == 0) {
      lost += lost_cycles(e, bridge, 1);
      sent.push_back(bridge.frame_bytes());
    }
    send(sent[rng() % sent.size()].data(), {0x7F000001u, 47098});
  }
  EXPECT_EQ(e.stats().count(DropReason::kBadMac), 502u);
  EXPECT_EQ(applied, 0);
  EXPECT_EQ(lost, 0);
  report("replayed_and_forged_target_frames", attempts, applied, 0, lost);
}

TEST_F(DriveSessionAttack, ForgedOrReplayedActualFramesAreDroppedByTheClient) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  start(bridge);
  dp::DriveClient& client = const_cast<dp::DriveClient&>(bridge.client());
  const Buffer answer = bridge.reply_bytes();
  const std::size_t n = bridge.last().size;
  int attempts = 0, applied = 0;
  // Replayed from the drives' address.
  ++attempts;
  if (client.receive(answer.data(), n, TestBridge::kDrivesAt) != dp::Received::kDropped) ++applied;
  // Forged: the positions changed, a new sequence number, the CRC recomputed.
  Buffer forged = answer;
  dp::ActualFrame a;
  ASSERT_EQ(dp::decode(forged.data(), n, a), DecodeStatus::kOk);
  a.sequence += 1;
  a.drives[0].position += 0.5;
  ASSERT_EQ(dp::encode(a, forged.data(), forged.size()), n);
  ++attempts;
  if (client.receive(forged.data(), n, TestBridge::kDrivesAt) != dp::Received::kDropped) ++applied;
  EXPECT_EQ(client.counters().dropped_duplicate, 1u);
  EXPECT_EQ(client.counters().dropped_bad_mac, 1u);
  const int lost = lost_cycles(e, bridge, 3);
  EXPECT_EQ(applied, 0);
  EXPECT_EQ(lost, 0);
  report("replayed_and_forged_actual_frames", attempts, applied, 0, lost);
}

TEST_F(DriveSessionAttack, AnOldSessionsIdentityReplyIsRefusedByARestartedBridge) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  dp::IdentityReply id;
  Buffer old_reply{};
  std::size_t old_size = 0;
  {
    TestBridge first(e);
    ASSERT_TRUE(first.identify(id));
    old_reply = first.reply_bytes();
    old_size = first.last().size > 0
                   ? first.last().size
                   : dp::frame_size(dp::FrameType::kIdentityReply, id.drive_count);
  }
  // A restarted bridge: its first request has the same sequence number (0) as the old one's,
  // so only the MAC (under a key from its new nonce) tells the old reply from a fresh one.
  TestBridge restarted(e);
  dp::DriveClient& client = const_cast<dp::DriveClient&>(restarted.client());
  Buffer request{};
  const std::size_t n = client.identity_request(request.data(), request.size());
  ASSERT_GT(n, 0u);
  EXPECT_EQ(client.receive(old_reply.data(), old_size, TestBridge::kDrivesAt),
            dp::Received::kDropped);
  EXPECT_EQ(client.counters().dropped_bad_mac, 1u);
  EXPECT_FALSE(client.identified());
  report("old_identity_reply", 1, client.identified() ? 1 : 0, 0, 0);
}

TEST_F(DriveSessionAttack, ControlMessagesNeedTheControlKeyAndAreOffByDefault) {
  emulator::DriveEmulator e;
  e.configure(setup_);
  TestBridge bridge(e);
  start(bridge);
  Buffer frame{}, out{};
  int attempts = 0, applied = 0;
  dp::ControlMessage c;
  c.sequence = 50;
  c.op = dp::ControlOp::kRaiseFault;
  c.drive = 1;
  const std::size_t n = dp::encode(c, dp::FrameType::kControl, frame.data(), frame.size());
  ++attempts;  // unsealed, from a foreign sender
  if (e.handle(frame.data(), n, kAttacker, bridge.now_ns, out.data(), out.size()).size > 0) {
    ++applied;
  }
  dp::seal(dp::MacKey(dp::derive_key(TestBridge::key, dp::kControlLabel)), frame.data(), n);
  const Buffer sealed = frame;
  EXPECT_GT(e.handle(frame.data(), n, kAttacker, bridge.now_ns, out.data(), out.size()).size, 0u);
  ++attempts;  // the same, replayed
  if (e.handle(sealed.data(), n, kAttacker, bridge.now_ns, out.data(), out.size()).size > 0) {
    ++applied;
  }
  EXPECT_EQ(e.stats().count(DropReason::kBadMac), 1u);
  EXPECT_EQ(e.stats().count(DropReason::kDuplicate), 1u);
  EXPECT_EQ(e.drive(1).state(), DriveState::kFault);  // the keyed one, switched on here
  EXPECT_EQ(applied, 0);
  report("control_messages", attempts, applied, 0, 0);

  // The shipped config: off, so even a keyed message is refused.
  const emulator::EmulatorConfig shipped =
      emulator::load_emulator_config(source_path("config/hardware/emulator.yaml"));
  EXPECT_FALSE(shipped.control_messages);
}

}  // namespace
}  // namespace pgpc
