#include "dds/crypto_cache.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <type_traits>

#include <dlfcn.h>
#include <link.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/obj_mac.h>

namespace {

using NewMacKeyFn = EVP_PKEY* (*)(int, ENGINE*, const unsigned char*, int);
using DigestSignInitFn = int (*)(EVP_MD_CTX*, EVP_PKEY_CTX**, const EVP_MD*, ENGINE*, EVP_PKEY*);

// OpenSSL's own definition of `name` (the next one after this executable's), or nullptr.
void* next_definition(const char* name) noexcept {
  void* f = dlvsym(RTLD_NEXT, name, "OPENSSL_3.0.0");
  return f != nullptr ? f : dlsym(RTLD_NEXT, name);
}

NewMacKeyFn openssl_new_mac_key() noexcept {
  static const auto f = reinterpret_cast<NewMacKeyFn>(next_definition("EVP_PKEY_new_mac_key"));
  return f;
}

DigestSignInitFn openssl_digest_sign_init() noexcept {
  static const auto f = reinterpret_cast<DigestSignInitFn>(next_definition("EVP_DigestSignInit"));
  return f;
}

bool enabled() noexcept {
  static const bool on = [] {
    const char* value = std::getenv("PGPC_CRYPTO_CACHE");
    return value == nullptr || std::strcmp(value, "0") != 0;
  }();
  return on;
}

// The address range of libfastrtps's loaded segments (empty if it is not loaded), found once.
struct AddressRange {
  std::uintptr_t begin = 0;
  std::uintptr_t end = 0;
};

int find_fastdds(dl_phdr_info* info, std::size_t, void* data) {
  if (info->dlpi_name == nullptr || std::strstr(info->dlpi_name, "libfastrtps.so") == nullptr)
    return 0;
  auto* range = static_cast<AddressRange*>(data);
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)& segment = info->dlpi_phdr[i];
    if (segment.p_type != PT_LOAD) continue;
    const std::uintptr_t begin = info->dlpi_addr + segment.p_vaddr;
    if (range->begin == 0 || begin < range->begin) range->begin = begin;
    range->end = std::max(range->end, begin + segment.p_memsz);
  }
  return 1;
}

const AddressRange& fastdds_range() noexcept {
  static const AddressRange range = [] {
    AddressRange found;
    dl_iterate_phdr(find_fastdds, &found);
    return found;
  }();
  return range;
}

std::atomic<bool> serve_every_caller{false};

// Whether a call that returns to `caller` is served from the cache: libfastrtps's calls only
// (the call sequences the cache was made for), unless a test says every caller.
bool served(const void* caller) noexcept {
  if (!enabled()) return false;
  if (serve_every_caller.load(std::memory_order_relaxed)) return true;
  const auto address = reinterpret_cast<std::uintptr_t>(caller);
  const AddressRange& range = fastdds_range();
  return address >= range.begin && address < range.end;
}

// The longest HMAC key cached (Fast DDS's are 16 or 32 bytes); longer ones go to OpenSSL.
constexpr int kMaxKeyBytes = 64;

struct Slot {
  EVP_PKEY* key = nullptr;          // one reference held by the cache; nullptr: free slot
  EVP_MD_CTX* sign_init = nullptr;  // initialised with `key` and SHA-256; may be nullptr
  std::uint64_t fingerprint = 0;    // of the key's bytes, to skip the others quickly
  std::uint64_t last_use = 0;       // the cache's use count when last returned (LRU eviction)
  int length = 0;
  std::array<unsigned char, kMaxKeyBytes> bytes{};
};

// Every member is trivially destructible and constant-initialised: nothing runs at exit.
struct Cache {
  std::mutex mutex;
  std::array<Slot, pgpc::dds::kSessionKeySlots> slots{};
  std::uint64_t uses = 0;
  std::atomic<std::uint64_t> hits{0};
  std::atomic<std::uint64_t> misses{0};
  std::atomic<std::uint64_t> evictions{0};
  std::atomic<std::uint64_t> copied_inits{0};
};

Cache cache;
static_assert(std::is_trivially_destructible_v<Cache>, "the cache must outlive every caller");

// FNV-1a of the key's bytes: only a filter before the constant-time comparison (which slot a
// key is in is no secret; its bytes are compared in full).
std::uint64_t fingerprint(const unsigned char* bytes, int length) noexcept {
  std::uint64_t hash = 14695981039346656037ULL;
  for (int i = 0; i < length; ++i) hash = (hash ^ bytes[i]) * 1099511628211ULL;
  return hash;
}

Slot* find_key(const unsigned char* bytes, int length, std::uint64_t print) noexcept {
  for (Slot& slot : cache.slots) {
    if (slot.key != nullptr && slot.fingerprint == print && slot.length == length &&
        CRYPTO_memcmp(slot.bytes.data(), bytes, static_cast<std::size_t>(length)) == 0)
      return &slot;
  }
  return nullptr;
}

void clear(Slot& slot) noexcept {
  EVP_MD_CTX_free(slot.sign_init);
  EVP_PKEY_free(slot.key);
  OPENSSL_cleanse(slot.bytes.data(), slot.bytes.size());
  slot = Slot{};
}

// A new HMAC key of `bytes`, cached with its initialised signing context; the caller's
// reference, or nullptr as OpenSSL would give.
EVP_PKEY* create_and_cache(const unsigned char* bytes, int length) noexcept {
  EVP_PKEY* key =
      EVP_PKEY_new_raw_private_key(EVP_PKEY_HMAC, nullptr, bytes, static_cast<std::size_t>(length));
  if (key == nullptr) return nullptr;
  EVP_MD_CTX* sign_init = EVP_MD_CTX_new();
  const DigestSignInitFn init = openssl_digest_sign_init();
  if (sign_init != nullptr &&
      (init == nullptr || init(sign_init, nullptr, EVP_sha256(), nullptr, key) != 1)) {
    EVP_MD_CTX_free(sign_init);
    sign_init = nullptr;
  }
  if (EVP_PKEY_up_ref(key) != 1) {  // the cache's reference; without it, do not cache
    EVP_MD_CTX_free(sign_init);
    return key;
  }
  const std::uint64_t print = fingerprint(bytes, length);
  std::lock_guard<std::mutex> lock(cache.mutex);
  if (Slot* twin = find_key(bytes, length, print); twin != nullptr) {
    // Another thread cached the same key meanwhile: keep its, give this one to the caller.
    EVP_MD_CTX_free(sign_init);
    EVP_PKEY_free(key);
    cache.misses.fetch_add(1, std::memory_order_relaxed);
    return key;
  }
  // A free slot, else the least recently used one.
  Slot* slot = &cache.slots[0];
  for (Slot& candidate : cache.slots) {
    if (candidate.key == nullptr) {
      slot = &candidate;
      break;
    }
    if (candidate.last_use < slot->last_use) slot = &candidate;
  }
  if (slot->key != nullptr) {
    clear(*slot);
    cache.evictions.fetch_add(1, std::memory_order_relaxed);
  }
  slot->key = key;
  slot->sign_init = sign_init;
  slot->fingerprint = print;
  slot->last_use = ++cache.uses;
  slot->length = length;
  std::memcpy(slot->bytes.data(), bytes, static_cast<std::size_t>(length));
  cache.misses.fetch_add(1, std::memory_order_relaxed);
  return key;
}

}  // namespace

extern "C" EVP_PKEY* EVP_PKEY_new_mac_key(int type, ENGINE* engine, const unsigned char* key,
                                          int keylen) {
  if (type != EVP_PKEY_HMAC || engine != nullptr || key == nullptr || keylen <= 0 ||
      keylen > kMaxKeyBytes || !served(__builtin_return_address(0))) {
    const NewMacKeyFn openssl = openssl_new_mac_key();
    return openssl != nullptr ? openssl(type, engine, key, keylen) : nullptr;
  }
  {
    const std::uint64_t print = fingerprint(key, keylen);
    std::lock_guard<std::mutex> lock(cache.mutex);
    if (Slot* slot = find_key(key, keylen, print);
        slot != nullptr && EVP_PKEY_up_ref(slot->key) == 1) {
      slot->last_use = ++cache.uses;
      cache.hits.fetch_add(1, std::memory_order_relaxed);
      return slot->key;
    }
  }
  return create_and_cache(key, keylen);
}

extern "C" int EVP_DigestSignInit(EVP_MD_CTX* ctx, EVP_PKEY_CTX** pctx, const EVP_MD* type,
                                  ENGINE* engine, EVP_PKEY* pkey) {
  // A fresh context only (no digest, no pkey context yet: what Fast DDS passes), from
  // libfastrtps.
  if (ctx != nullptr && pctx == nullptr && engine == nullptr && type != nullptr &&
      pkey != nullptr && EVP_MD_get_type(type) == NID_sha256 &&
      EVP_MD_CTX_get0_md(ctx) == nullptr && EVP_MD_CTX_get_pkey_ctx(ctx) == nullptr &&
      served(__builtin_return_address(0))) {
    std::lock_guard<std::mutex> lock(cache.mutex);
    for (const Slot& slot : cache.slots) {
      if (slot.key != pkey || slot.sign_init == nullptr) continue;
      if (EVP_MD_CTX_copy_ex(ctx, slot.sign_init) == 1) {
        EVP_MD_CTX_set_flags(ctx, EVP_MD_CTX_FLAG_FINALISE);
        cache.copied_inits.fetch_add(1, std::memory_order_relaxed);
        return 1;
      }
      break;  // the copy failed: initialise as OpenSSL would
    }
  }
  const DigestSignInitFn openssl = openssl_digest_sign_init();
  return openssl != nullptr ? openssl(ctx, pctx, type, engine, pkey) : 0;
}

namespace pgpc::dds {

CryptoCacheCounts crypto_cache_counts() noexcept {
  CryptoCacheCounts counts;
  counts.exported =
      dlsym(RTLD_DEFAULT, "EVP_PKEY_new_mac_key") == reinterpret_cast<void*>(&EVP_PKEY_new_mac_key);
  counts.active = enabled() && counts.exported && fastdds_range().end != 0;
  counts.hits = cache.hits.load(std::memory_order_relaxed);
  counts.misses = cache.misses.load(std::memory_order_relaxed);
  counts.evictions = cache.evictions.load(std::memory_order_relaxed);
  counts.copied_inits = cache.copied_inits.load(std::memory_order_relaxed);
  return counts;
}

void crypto_cache_serve_every_caller(bool on) noexcept {
  serve_every_caller.store(on, std::memory_order_relaxed);
}

}  // namespace pgpc::dds
