#pragma once
// The drive link's session keys and message authentication (README.md, "Session and MAC").
//
//   pre-shared key K (32 bytes, a per-deployment key file, 0600)
//   hello key    K_h = HMAC-SHA256(K, "pgpc drive link v2 hello")      identity requests
//   control key  K_c = HMAC-SHA256(K, "pgpc drive link v2 control")    control messages
//   session key  K_s = HMAC-SHA256(K, "pgpc drive link v2 session" || 0x00 || N_b || N_d)
//                (N_b the bridge's nonce of the identity request, N_d the drives' of the reply;
//                16 random bytes each)                                 every other frame
//   MAC          the first 16 bytes of HMAC-SHA256(key, header || body), before the CRC
//
// HMAC is RFC 2104 over OpenSSL's SHA-256. MacKey precomputes the two padded key blocks once,
// so a MAC costs two SHA-256 finalisations and no allocation: OpenSSL 3.0's EVP_MAC re-init
// allocates twice per message (measured), which the per-sample path must not. A unit test
// checks MacKey against OpenSSL's HMAC() and RFC 4231's test vectors.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace pgpc::drive_protocol {

inline constexpr std::size_t kKeySize = 32;     ///< pre-shared and derived keys [bytes]
inline constexpr std::size_t kNonceSize = 16;   ///< session nonces [bytes]
inline constexpr std::size_t kMacSize = 16;     ///< HMAC-SHA256 truncated to this [bytes]
inline constexpr std::size_t kDigestSize = 32;  ///< SHA-256

using LinkKey = std::array<std::uint8_t, kKeySize>;
using Nonce = std::array<std::uint8_t, kNonceSize>;
using Digest = std::array<std::uint8_t, kDigestSize>;

/// HMAC-SHA256 with one key, its padded blocks hashed once at set().
class MacKey {
 public:
  MacKey() = default;
  explicit MacKey(const LinkKey& key) noexcept { set(key); }
  void set(const LinkKey& key) noexcept;
  void clear() noexcept;
  bool is_set() const noexcept { return set_; }
  /// The full HMAC-SHA256 of data[0, size); all zeros when no key is set.
  Digest compute(const std::uint8_t* data, std::size_t size) const noexcept;

 private:
  alignas(16) std::array<std::uint8_t, 256> state_{};  // two SHA256_CTX: inner, outer
  bool set_ = false;
};

/// Writes the MAC of frame[0, size - 20) at size - 20 and then the CRC (size >= header + 20).
void seal(const MacKey& key, std::uint8_t* frame, std::size_t size) noexcept;
/// True when the frame's MAC field is the MAC of what it covers (constant-time comparison).
bool verify_mac(const MacKey& key, const std::uint8_t* frame, std::size_t size) noexcept;

/// K_h, K_c: HMAC-SHA256(psk, label).
LinkKey derive_key(const LinkKey& psk, const char* label) noexcept;
inline constexpr const char* kHelloLabel = "pgpc drive link v2 hello";
inline constexpr const char* kControlLabel = "pgpc drive link v2 control";
/// K_s from both nonces.
LinkKey derive_session_key(const LinkKey& psk, const Nonce& bridge, const Nonce& drives) noexcept;

/// 16 bytes from OpenSSL's RAND_bytes (the system's CSPRNG); false if it failed.
bool make_nonce(Nonce& out) noexcept;

/// Reads a key file: exactly 64 hexadecimal digits (an optional newline after them), a regular
/// file readable by its owner only (mode 0600 or 0400), not all zeros. Throws
/// std::invalid_argument "FILE: reason" otherwise (a missing file names the script that makes
/// one: deploy/drive_link_key).
LinkKey load_link_key(const std::string& file);

/// Where a config without key_file finds the deployment's key: deploy/keys/drive_link.key in
/// the directory of `from_file` or the nearest one above it that has it; "" if none does.
std::string find_deployment_key(const std::string& from_file);
inline constexpr const char* kDeploymentKeyPath = "deploy/keys/drive_link.key";

}  // namespace pgpc::drive_protocol
