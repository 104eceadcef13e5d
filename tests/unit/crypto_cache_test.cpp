// The crypto cache (dds/crypto_cache.hpp): the calls Fast DDS 2.9 makes to derive a session key
// give OpenSSL's HMAC-SHA256 whether the key is cached or not, for every key, past the cache's
// capacity, for a key evicted while held, and from several threads evicting; other uses of
// those functions, and every call from outside libfastrtps, go to OpenSSL. The cases that play
// Fast DDS serve this binary's calls (crypto_cache_serve_every_caller); that libfastrtps binds
// to the cache in the real processes is checked by the lockstep cases
// (support/lockstep_check.cpp: every secure process's crypto_cache figures).

#include "dds/crypto_cache.hpp"

#include <gtest/gtest.h>
#include <openssl/ec.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <array>
#include <cstdint>
#include <thread>
#include <utility>
#include <vector>

namespace pgpc::dds {
namespace {

using Mac = std::array<unsigned char, 64>;

// What AESGCMGMAC_Transform::compute_sessionkey does with OpenSSL (Fast DDS 2.9.1), with the
// digest as a parameter; the MAC's length in *length.
Mac fastdds_sequence(const std::vector<unsigned char>& key, const std::vector<unsigned char>& data,
                     const EVP_MD* md = EVP_sha256(), std::size_t* length = nullptr) {
  Mac mac{};
  EVP_PKEY* pkey =
      EVP_PKEY_new_mac_key(EVP_PKEY_HMAC, nullptr, key.data(), static_cast<int>(key.size()));
  EXPECT_NE(pkey, nullptr);
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EXPECT_EQ(EVP_DigestSignInit(ctx, nullptr, md, nullptr, pkey), 1);
  EXPECT_EQ(EVP_DigestSignUpdate(ctx, data.data(), data.size()), 1);
  std::size_t size = 0;
  EXPECT_EQ(EVP_DigestSignFinal(ctx, nullptr, &size), 1);
  EXPECT_LE(size, mac.size());
  EXPECT_EQ(EVP_DigestSignFinal(ctx, mac.data(), &size), 1);
  EVP_PKEY_free(pkey);
  EVP_MD_CTX_free(ctx);
  if (length != nullptr) *length = size;
  return mac;
}

// OpenSSL's one-shot HMAC, which goes through neither function.
Mac one_shot(const std::vector<unsigned char>& key, const std::vector<unsigned char>& data,
             const EVP_MD* md = EVP_sha256()) {
  Mac mac{};
  unsigned int size = 0;
  EXPECT_NE(HMAC(md, key.data(), static_cast<int>(key.size()), data.data(), data.size(), mac.data(),
                 &size),
            nullptr);
  return mac;
}

// EVP_DigestSignInit with SHA-256 on `ctx` (as it is) and `pkey`, then the MAC of `data`; and
// whether the initialisation was answered from the cache (copied_inits went up).
std::pair<Mac, bool> init_and_sign(EVP_MD_CTX* ctx, EVP_PKEY* pkey,
                                   const std::vector<unsigned char>& data) {
  const std::uint64_t copied_before = crypto_cache_counts().copied_inits;
  Mac mac{};
  std::size_t size = mac.size();
  EXPECT_EQ(EVP_DigestSignInit(ctx, nullptr, EVP_sha256(), nullptr, pkey), 1);
  const bool copied = crypto_cache_counts().copied_inits != copied_before;
  EXPECT_EQ(EVP_DigestSignUpdate(ctx, data.data(), data.size()), 1);
  EXPECT_EQ(EVP_DigestSignFinal(ctx, mac.data(), &size), 1);
  return {mac, copied};
}

std::vector<unsigned char> bytes(std::size_t n, std::uint32_t seed) {
  std::vector<unsigned char> out(n);
  std::uint32_t x = seed * 2654435761U + 1U;
  for (auto& b : out) {
    x = x * 1664525U + 1013904223U;
    b = static_cast<unsigned char>(x >> 24);
  }
  return out;
}

// Plays Fast DDS: this binary's calls are served as libfastrtps's would be.
class CryptoCache : public ::testing::Test {
 protected:
  void SetUp() override { crypto_cache_serve_every_caller(true); }
  void TearDown() override { crypto_cache_serve_every_caller(false); }
};

TEST_F(CryptoCache, IsExportedByAnExecutableThatLinksIt) {
  EXPECT_TRUE(crypto_cache_counts().exported)
      << "EVP_PKEY_new_mac_key is not this executable's: libfastrtps would bypass the cache";
}

TEST_F(CryptoCache, AHitGivesTheSameMacAsOpenSsl) {
  for (const std::size_t key_bytes : {16u, 32u}) {
    const auto key = bytes(key_bytes, 1000 + static_cast<std::uint32_t>(key_bytes));
    const auto data = bytes(46, 7);
    const CryptoCacheCounts before = crypto_cache_counts();
    EXPECT_EQ(fastdds_sequence(key, data), one_shot(key, data));  // the miss
    const CryptoCacheCounts after_miss = crypto_cache_counts();
    EXPECT_EQ(after_miss.misses, before.misses + 1);
    for (int i = 0; i < 3; ++i) {
      const auto other_data = bytes(46, 100 + static_cast<std::uint32_t>(i));
      EXPECT_EQ(fastdds_sequence(key, other_data), one_shot(key, other_data)) << "hit " << i;
    }
    const CryptoCacheCounts after = crypto_cache_counts();
    EXPECT_EQ(after.hits, after_miss.hits + 3);
    EXPECT_EQ(after.misses, after_miss.misses);
    EXPECT_EQ(after.copied_inits, before.copied_inits + 4);
  }
}

TEST_F(CryptoCache, KeysThatDifferInOneByteAreNotConfused) {
  const auto data = bytes(46, 9);
  auto key = bytes(32, 5);
  const Mac first = fastdds_sequence(key, data);
  key[31] ^= 0x01;
  const Mac second = fastdds_sequence(key, data);
  EXPECT_NE(first, second);
  EXPECT_EQ(second, one_shot(key, data));
}

TEST_F(CryptoCache, PastItsCapacityEvictsAndStaysExact) {
  const CryptoCacheCounts before = crypto_cache_counts();
  const auto data = bytes(46, 11);
  const auto hot = bytes(32, 424242);
  const std::size_t keys = 2 * kSessionKeySlots;
  for (std::size_t i = 0; i < keys; ++i) {
    const auto key = bytes(32, 5000 + static_cast<std::uint32_t>(i));
    ASSERT_EQ(fastdds_sequence(key, data), one_shot(key, data)) << "key " << i;
    // A key in use all along is never the least recently used one.
    ASSERT_EQ(fastdds_sequence(hot, data), one_shot(hot, data)) << "hot key after key " << i;
  }
  const CryptoCacheCounts after = crypto_cache_counts();
  EXPECT_GE(after.evictions - before.evictions, keys - kSessionKeySlots);
  EXPECT_LE(after.misses - before.misses, keys + 1) << "the hot key was evicted";
}

TEST_F(CryptoCache, AKeyEvictedWhileHeldStillSignsRight) {
  const auto key = bytes(32, 8080);
  const auto data = bytes(46, 8081);
  EVP_PKEY* held = EVP_PKEY_new_mac_key(EVP_PKEY_HMAC, nullptr, key.data(), 32);
  ASSERT_NE(held, nullptr);
  for (std::size_t i = 0; i < 2 * kSessionKeySlots; ++i) {
    const auto other = bytes(32, 20000 + static_cast<std::uint32_t>(i));
    fastdds_sequence(other, data);
  }
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  const auto [mac, copied] = init_and_sign(ctx, held, data);
  EXPECT_FALSE(copied) << "an evicted key's initialisation came from the cache";
  EXPECT_EQ(mac, one_shot(key, data));
  EVP_MD_CTX_free(ctx);
  EVP_PKEY_free(held);
}

TEST_F(CryptoCache, AContextAlreadyInUseIsInitialisedByOpenSsl) {
  const auto key = bytes(32, 6060);
  const auto data = bytes(46, 6061);
  fastdds_sequence(key, data);  // cached
  EVP_PKEY* pkey = EVP_PKEY_new_mac_key(EVP_PKEY_HMAC, nullptr, key.data(), 32);
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  ASSERT_EQ(EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr), 1);  // a digest set: not fresh
  const auto [mac, copied] = init_and_sign(ctx, pkey, data);
  EXPECT_FALSE(copied);
  EXPECT_EQ(mac, one_shot(key, data));
  EVP_MD_CTX_free(ctx);
  EVP_PKEY_free(pkey);
}

TEST_F(CryptoCache, OtherDigestsAndKeyTypesGoToOpenSsl) {
  const auto key = bytes(32, 77);
  const auto data = bytes(46, 78);
  fastdds_sequence(key, data);  // cached
  const CryptoCacheCounts before = crypto_cache_counts();
  std::size_t length = 0;
  EXPECT_EQ(fastdds_sequence(key, data, EVP_sha512(), &length), one_shot(key, data, EVP_sha512()));
  EXPECT_EQ(length, 64u);
  EXPECT_EQ(crypto_cache_counts().copied_inits, before.copied_inits)
      << "a SHA-512 initialisation was answered from the SHA-256 context";

  // Not an HMAC key: OpenSSL's own EVP_PKEY_new_mac_key, whatever it makes of it.
  const CryptoCacheCounts before_rsa = crypto_cache_counts();
  EVP_PKEY_free(EVP_PKEY_new_mac_key(EVP_PKEY_RSA, nullptr, key.data(), 32));
  const CryptoCacheCounts after_rsa = crypto_cache_counts();
  EXPECT_EQ(after_rsa.misses, before_rsa.misses);
  EXPECT_EQ(after_rsa.hits, before_rsa.hits);

  // A signing key (what PKI-DH authentication signs with): OpenSSL's EVP_DigestSignInit, and
  // the signature verifies.
  EVP_PKEY* ec = EVP_EC_gen("P-256");
  ASSERT_NE(ec, nullptr);
  EVP_MD_CTX* sign = EVP_MD_CTX_new();
  EVP_PKEY_CTX* pctx = nullptr;
  ASSERT_EQ(EVP_DigestSignInit(sign, &pctx, EVP_sha256(), nullptr, ec), 1);
  ASSERT_EQ(EVP_DigestSignUpdate(sign, data.data(), data.size()), 1);
  std::array<unsigned char, 128> signature{};
  std::size_t size = signature.size();
  ASSERT_EQ(EVP_DigestSignFinal(sign, signature.data(), &size), 1);
  EVP_MD_CTX* verify = EVP_MD_CTX_new();
  ASSERT_EQ(EVP_DigestVerifyInit(verify, nullptr, EVP_sha256(), nullptr, ec), 1);
  EXPECT_EQ(EVP_DigestVerify(verify, signature.data(), size, data.data(), data.size()), 1);
  EVP_MD_CTX_free(verify);
  EVP_MD_CTX_free(sign);
  EVP_PKEY_free(ec);
  EXPECT_EQ(crypto_cache_counts().copied_inits, before.copied_inits);
}

TEST_F(CryptoCache, ThreadsDerivingAndEvictingAllGetOpenSslsMac) {
  // More keys than slots, so that threads evict while others copy; every key creation is
  // counted once, as a hit or a miss (a twin insert too).
  constexpr int kThreads = 4;
  constexpr int kRounds = 600;
  const std::size_t key_count = kSessionKeySlots + kSessionKeySlots / 2 + 108;
  std::vector<std::vector<unsigned char>> keys;
  for (std::size_t k = 0; k < key_count; ++k)
    keys.push_back(bytes(32, 90000 + static_cast<std::uint32_t>(k)));
  const CryptoCacheCounts before = crypto_cache_counts();
  std::vector<int> wrong(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int r = 0; r < kRounds; ++r) {
        const auto& key = keys[static_cast<std::size_t>(r * 7 + t * 31) % keys.size()];
        const auto data = bytes(46, static_cast<std::uint32_t>(t * kRounds + r));
        if (fastdds_sequence(key, data) != one_shot(key, data))
          ++wrong[static_cast<std::size_t>(t)];
      }
    });
  }
  for (auto& thread : threads) thread.join();
  for (int t = 0; t < kThreads; ++t)
    EXPECT_EQ(wrong[static_cast<std::size_t>(t)], 0) << "thread " << t;
  const CryptoCacheCounts after = crypto_cache_counts();
  EXPECT_EQ((after.hits - before.hits) + (after.misses - before.misses),
            static_cast<std::uint64_t>(kThreads * kRounds));
  EXPECT_GT(after.evictions, before.evictions) << "no eviction ran beside the copies";
}

// Without the fixture: a call from this binary is not libfastrtps's, so it is OpenSSL's, and a
// context reused for a rolling MAC (which the cache's FINALISE copies would break) works.
TEST(CryptoCacheCallers, CallsFromOutsideLibfastrtpsGoToOpenSsl) {
  const auto key = bytes(32, 4040);
  const auto first = bytes(46, 4041);
  const auto second = bytes(46, 4042);
  const CryptoCacheCounts before = crypto_cache_counts();
  EXPECT_EQ(fastdds_sequence(key, first), one_shot(key, first));
  EVP_PKEY* pkey = EVP_PKEY_new_mac_key(EVP_PKEY_HMAC, nullptr, key.data(), 32);
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  Mac mac{};
  std::size_t size = mac.size();
  ASSERT_EQ(EVP_DigestSignInit(ctx, nullptr, EVP_sha256(), nullptr, pkey), 1);
  ASSERT_EQ(EVP_DigestSignUpdate(ctx, first.data(), first.size()), 1);
  ASSERT_EQ(EVP_DigestSignFinal(ctx, mac.data(), &size), 1);
  EXPECT_EQ(mac, one_shot(key, first));
  // Rolling on: more data after the first MAC, the MAC of both.
  std::vector<unsigned char> both = first;
  both.insert(both.end(), second.begin(), second.end());
  ASSERT_EQ(EVP_DigestSignUpdate(ctx, second.data(), second.size()), 1);
  size = mac.size();
  ASSERT_EQ(EVP_DigestSignFinal(ctx, mac.data(), &size), 1);
  EXPECT_EQ(mac, one_shot(key, both));
  EVP_MD_CTX_free(ctx);
  EVP_PKEY_free(pkey);
  const CryptoCacheCounts after = crypto_cache_counts();
  EXPECT_EQ(after.hits, before.hits);
  EXPECT_EQ(after.misses, before.misses);
  EXPECT_EQ(after.copied_inits, before.copied_inits);
}

}  // namespace
}  // namespace pgpc::dds
