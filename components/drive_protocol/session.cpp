// OpenSSL 3 deprecates the low-level SHA256_* calls in favour of EVP_MD, whose contexts
// allocate; they are kept here on purpose (see session.hpp).
#define OPENSSL_SUPPRESS_DEPRECATED
#include "drive_protocol/session.hpp"

#include <openssl/crypto.h>
#include <openssl/rand.h>
#include <openssl/sha.h>
#include <sys/stat.h>

#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "drive_protocol/crc32.hpp"
#include "drive_protocol/frames.hpp"

namespace pgpc::drive_protocol {

namespace {

constexpr std::size_t kBlockSize = 64;  // SHA-256's
static_assert(2 * sizeof(SHA256_CTX) <= 256, "MacKey::state_ holds two SHA256_CTX");

void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu);
}

}  // namespace

void MacKey::set(const LinkKey& key) noexcept {
  std::array<std::uint8_t, kBlockSize> pad{};
  SHA256_CTX inner, outer;
  for (std::size_t i = 0; i < kBlockSize; ++i) {
    pad[i] = static_cast<std::uint8_t>((i < key.size() ? key[i] : 0u) ^ 0x36u);
  }
  SHA256_Init(&inner);
  SHA256_Update(&inner, pad.data(), pad.size());
  for (std::size_t i = 0; i < kBlockSize; ++i) {
    pad[i] = static_cast<std::uint8_t>((i < key.size() ? key[i] : 0u) ^ 0x5Cu);
  }
  SHA256_Init(&outer);
  SHA256_Update(&outer, pad.data(), pad.size());
  std::memcpy(state_.data(), &inner, sizeof inner);
  std::memcpy(state_.data() + sizeof inner, &outer, sizeof outer);
  OPENSSL_cleanse(pad.data(), pad.size());
  OPENSSL_cleanse(&inner, sizeof inner);
  OPENSSL_cleanse(&outer, sizeof outer);
  set_ = true;
}

void MacKey::clear() noexcept {
  OPENSSL_cleanse(state_.data(), state_.size());
  set_ = false;
}

Digest MacKey::compute(const std::uint8_t* data, std::size_t size) const noexcept {
  Digest out{};
  if (!set_) return out;
  SHA256_CTX c;
  Digest inner_hash{};
  std::memcpy(&c, state_.data(), sizeof c);
  SHA256_Update(&c, data, size);
  SHA256_Final(inner_hash.data(), &c);
  std::memcpy(&c, state_.data() + sizeof c, sizeof c);
  SHA256_Update(&c, inner_hash.data(), inner_hash.size());
  SHA256_Final(out.data(), &c);
  OPENSSL_cleanse(&c, sizeof c);
  return out;
}

void seal(const MacKey& key, std::uint8_t* frame, std::size_t size) noexcept {
  if (frame == nullptr || size < kHeaderSize + kMacSize + kCrcSize) return;
  const std::size_t mac_at = size - kCrcSize - kMacSize;
  const Digest d = key.compute(frame, mac_at);
  std::memcpy(frame + mac_at, d.data(), kMacSize);
  put_u32(frame + size - kCrcSize, crc32(frame, size - kCrcSize));
}

bool verify_mac(const MacKey& key, const std::uint8_t* frame, std::size_t size) noexcept {
  if (!key.is_set() || frame == nullptr || size < kHeaderSize + kMacSize + kCrcSize) return false;
  const std::size_t mac_at = size - kCrcSize - kMacSize;
  const Digest d = key.compute(frame, mac_at);
  return CRYPTO_memcmp(d.data(), frame + mac_at, kMacSize) == 0;
}

LinkKey derive_key(const LinkKey& psk, const char* label) noexcept {
  const MacKey k(psk);
  const Digest d = k.compute(reinterpret_cast<const std::uint8_t*>(label), std::strlen(label));
  LinkKey out{};
  std::memcpy(out.data(), d.data(), out.size());
  return out;
}

LinkKey derive_session_key(const LinkKey& psk, const Nonce& bridge, const Nonce& drives) noexcept {
  static constexpr char kLabel[] = "pgpc drive link v2 session";
  std::array<std::uint8_t, sizeof kLabel + 2 * kNonceSize> input{};  // label, 0x00, N_b, N_d
  std::memcpy(input.data(), kLabel, sizeof kLabel);                  // its NUL is the separator
  std::memcpy(input.data() + sizeof kLabel, bridge.data(), kNonceSize);
  std::memcpy(input.data() + sizeof kLabel + kNonceSize, drives.data(), kNonceSize);
  const Digest d = MacKey(psk).compute(input.data(), input.size());
  LinkKey out{};
  std::memcpy(out.data(), d.data(), out.size());
  return out;
}

bool make_nonce(Nonce& out) noexcept {
  return RAND_bytes(out.data(), static_cast<int>(out.size())) == 1;
}

LinkKey load_link_key(const std::string& file) {
  const auto fail = [&file](const std::string& why) {
    throw std::invalid_argument(file + ": " + why);
  };
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    fail("no such key file (make one with deploy/drive_link_key " + file + ")");
  }
  if (S_ISDIR(st.st_mode)) fail("a directory, not a key file");
  if (!S_ISREG(st.st_mode)) fail("not a regular file");
  if ((st.st_mode & 0077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    fail(std::string("permissions ") + mode +
         ": a key file must be readable by its owner only (chmod 600 " + file + ")");
  }
  if (st.st_size > 256) fail("too large for a key file (" + std::to_string(st.st_size) + " bytes)");
  std::ifstream in(file, std::ios::binary);
  if (!in) fail("cannot be read");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!text.empty() && text.back() == '\n') text.pop_back();
  if (text.size() != 2 * kKeySize) {
    fail("expected " + std::to_string(2 * kKeySize) + " hexadecimal digits (a " +
         std::to_string(kKeySize) + "-byte key), got " + std::to_string(text.size()) +
         " characters");
  }
  LinkKey key{};
  bool nonzero = false;
  for (std::size_t i = 0; i < kKeySize; ++i) {
    const auto hex = [&](char c) -> int {
      if (!std::isxdigit(static_cast<unsigned char>(c))) fail("not a hexadecimal digit in the key");
      return std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : std::tolower(c) - 'a' + 10;
    };
    key[i] = static_cast<std::uint8_t>(hex(text[2 * i]) * 16 + hex(text[2 * i + 1]));
    nonzero = nonzero || key[i] != 0;
  }
  OPENSSL_cleanse(text.data(), text.size());
  if (!nonzero) fail("an all-zero key");
  return key;
}

std::string find_deployment_key(const std::string& from_file) {
  namespace fs = std::filesystem;
  std::error_code error;
  fs::path dir = fs::absolute(fs::path(from_file), error).parent_path();
  while (!error && !dir.empty()) {
    const fs::path candidate = dir / kDeploymentKeyPath;
    if (fs::exists(candidate, error)) return candidate.lexically_normal().string();
    if (dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  return "";
}

}  // namespace pgpc::drive_protocol
