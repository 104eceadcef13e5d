// What DDS Security's session-key derivation costs a receiver, per protected message level
// (Google Benchmark; dds/crypto_cache.hpp). The sequence is Fast DDS 2.9.1's
// (AESGCMGMAC_Transform::compute_sessionkey): an HMAC key of the master key, a digest-sign
// context with SHA-256, the 46 bytes of "SessionKey" | salt | session id, the MAC. Numbers go
// to the README with the machine named; nothing here is asserted.

#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <openssl/evp.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "dds/crypto_cache.hpp"

namespace {

using NewMacKeyFn = EVP_PKEY* (*)(int, ENGINE*, const unsigned char*, int);
using DigestSignInitFn = int (*)(EVP_MD_CTX*, EVP_PKEY_CTX**, const EVP_MD*, ENGINE*, EVP_PKEY*);

struct Functions {
  NewMacKeyFn new_mac_key;
  DigestSignInitFn digest_sign_init;
};

// This executable's definitions (the cache) or OpenSSL's own (the next ones).
Functions functions(bool cached) {
  if (cached) return {&EVP_PKEY_new_mac_key, &EVP_DigestSignInit};
  return {
      reinterpret_cast<NewMacKeyFn>(dlvsym(RTLD_NEXT, "EVP_PKEY_new_mac_key", "OPENSSL_3.0.0")),
      reinterpret_cast<DigestSignInitFn>(dlvsym(RTLD_NEXT, "EVP_DigestSignInit", "OPENSSL_3.0.0"))};
}

/// cached: 0 OpenSSL's functions (what Fast DDS does without the cache), 1 the cache's.
void SessionKeyDerivation(benchmark::State& state) {
  const Functions f = functions(state.range(0) != 0);
  // This binary's calls stand for libfastrtps's (the cache serves only those otherwise).
  pgpc::dds::crypto_cache_serve_every_caller(state.range(0) != 0);
  if (f.new_mac_key == nullptr || f.digest_sign_init == nullptr) {
    state.SkipWithError("OpenSSL's EVP_PKEY_new_mac_key / EVP_DigestSignInit not found");
    return;
  }
  std::array<unsigned char, 32> master_key{};
  for (std::size_t i = 0; i < master_key.size(); ++i)
    master_key[i] = static_cast<unsigned char>(i * 7 + 1);
  std::array<unsigned char, 46> source{};
  std::array<unsigned char, 32> session_key{};
  std::uint32_t session_id = 0;
  for (auto _ : state) {
    source[42] = static_cast<unsigned char>(++session_id);
    EVP_PKEY* key = f.new_mac_key(EVP_PKEY_HMAC, nullptr, master_key.data(), 32);
    EVP_MD_CTX* ctx = EVP_MD_CTX_new();
    f.digest_sign_init(ctx, nullptr, EVP_sha256(), nullptr, key);
    EVP_DigestSignUpdate(ctx, source.data(), source.size());
    std::size_t length = 0;
    EVP_DigestSignFinal(ctx, nullptr, &length);
    EVP_DigestSignFinal(ctx, session_key.data(), &length);
    EVP_PKEY_free(key);
    EVP_MD_CTX_free(ctx);
    benchmark::DoNotOptimize(session_key.data());
  }
  state.SetLabel(state.range(0) != 0 ? "session-key cache" : "OpenSSL, no cache");
}
BENCHMARK(SessionKeyDerivation)->ArgName("cached")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
