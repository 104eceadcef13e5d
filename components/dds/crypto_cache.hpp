#pragma once
// What Fast DDS's crypto plugin asks OpenSSL for on every protected message, made once.
//
// Fast DDS 2.9's AES-GCM-GMAC plugin derives the session key of every protected RTPS message
// and submessage it decodes, with no cache: HMAC-SHA256(master key, "SessionKey" | salt |
// session id) through OpenSSL 3's EVP_PKEY_new_mac_key, EVP_DigestSignInit and two
// EVP_DigestSignFinal (the length, then the MAC). OpenSSL 3.0 builds a provider key and fetches
// the HMAC signature and key management by name each time, and the second final duplicates the
// context: 5.3 us per derivation on this machine, 57 % of a secure process's instructions by
// callgrind (deploy/README.md, "What protection costs").
//
// This file defines those OpenSSL functions in every executable that links pgpc_dds.
// libfastrtps calls them through its PLT, so the dynamic linker binds its calls to these
// definitions (an executable's symbols come first in the global scope); every other symbol is
// still OpenSSL's. What they do:
//   - EVP_PKEY_new_mac_key(EVP_PKEY_HMAC, no engine, key): the HMAC key of those bytes from a
//     small cache, with a reference for the caller (who frees it as before). A miss creates
//     the key with OpenSSL (EVP_PKEY_new_raw_private_key, what EVP_PKEY_new_mac_key is in 3.0)
//     and a digest-sign context initialised with it and SHA-256, and keeps both.
//   - EVP_DigestSignInit(ctx, no pkey ctx, SHA-256, no engine, a cached key): the context is
//     a copy of that initialised one (EVP_MD_CTX_copy_ex), which is the state the
//     initialisation would have left, marked EVP_MD_CTX_FLAG_FINALISE: its final is computed in
//     place instead of on a duplicate, so the context takes no update after its MAC (Fast DDS
//     asks for the length, then the MAC, then frees it).
//   - Anything else goes to OpenSSL's own function (dlvsym RTLD_NEXT): another key type, an
//     engine, a digest, an RSA or EC signing key, a context already in use, and every call that
//     does not come from libfastrtps (the return address outside its loaded segments, found
//     once with dl_iterate_phdr). The cache is made for Fast DDS's two call sequences
//     (AESGCMGMAC_Transform::compute_sessionkey and AESGCMGMAC_KeyFactory: a fresh context,
//     the length, the MAC, free); another caller's rolling MAC on a FINALISE context would
//     come out wrong, so no other caller gets it.
// The MAC is the same bytes (tests/unit/crypto_cache_test.cpp checks it against OpenSSL's
// one-shot HMAC); a derivation costs 0.6 us instead of 5.3 us (tests/benchmark/dds_bench.cpp,
// one key that always hits: the best case).
//
// Not done: the AES-GCM ciphers. Fast DDS passes OpenSSL's legacy EVP_aes_256_gcm(), for which
// OpenSSL 3 fetches the provider's cipher at every init (about 0.4 us of a 0.9 us encryption).
// Returning a fetched cipher from an EVP_aes_256_gcm() of our own does not work: libcrypto's
// own initialisation calls it through its PLT too (to register the legacy ciphers by name), so
// it would register ours, and the fetch inside it waits for that same initialisation (tried:
// deadlock in OPENSSL_init_crypto).
//
// The key cache holds at most kSessionKeySlots keys, the least recently used evicted; keys are
// compared in constant time (CRYPTO_memcmp) and wiped on eviction (EVP_PKEY_free cleanses HMAC
// keys). A master key then lives in the process until it is evicted or the process exits,
// where Fast DDS would have dropped its own copy when the peer left: the same process holds
// the peers' live keys anyway, so nothing that can read one cannot read the other. Fast DDS's
// key factory also creates one key per handshake that is never used again; those count as
// misses and age out. Storage is constant-initialised and never destroyed, so a Fast DDS thread
// still decoding during exit finds it; a hit then still works, a miss after OpenSSL's own
// atexit cleanup crashes in OpenSSL as it would without the cache. PGPC_CRYPTO_CACHE=0 in the
// environment switches all of it off (every call then goes to OpenSSL), for a measurement or a
// suspicion.

#include <cstddef>
#include <cstdint>

namespace pgpc::dds {

inline constexpr std::size_t kSessionKeySlots = 128;

struct CryptoCacheCounts {
  /// Whether the dynamic linker binds EVP_PKEY_new_mac_key to this file's definition (false in
  /// an executable that does not export it, e.g. linked with -Wl,--exclude-libs).
  bool exported = false;
  /// exported, libfastrtps loaded, and not switched off by PGPC_CRYPTO_CACHE=0.
  bool active = false;
  std::uint64_t hits = 0;          ///< HMAC keys returned from the cache
  std::uint64_t misses = 0;        ///< HMAC keys created (and cached)
  std::uint64_t evictions = 0;     ///< HMAC keys dropped for a new one
  std::uint64_t copied_inits = 0;  ///< EVP_DigestSignInit answered by a copy of the cached context
};

/// The cache's figures since the process started (stats files report them under security).
CryptoCacheCounts crypto_cache_counts() noexcept;

/// For the tests and the benchmark of this file, which call the two functions themselves:
/// serve every caller, not only libfastrtps (default off).
void crypto_cache_serve_every_caller(bool on) noexcept;

}  // namespace pgpc::dds
