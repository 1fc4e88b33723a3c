#include "common/alloc_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>

// glibc exports its allocator under these names; replacing the public symbols in the executable is
// supported by glibc ("Replacing malloc" in its manual) as long as the whole family is replaced.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* ptr);
}

namespace {
std::atomic<std::size_t> g_allocations{0};
inline void count_one() noexcept { g_allocations.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

namespace mcpc::test {
std::size_t allocation_count() noexcept { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace mcpc::test

#if defined(__SANITIZE_ADDRESS__)
#define MCPC_ALLOC_COUNTER_HOOKS 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MCPC_ALLOC_COUNTER_HOOKS 1
#endif
#endif

#ifdef MCPC_ALLOC_COUNTER_HOOKS
// Under AddressSanitizer the allocator belongs to the sanitizer (replacing malloc would bypass
// its checks or clash with its interceptors): count through its allocation hooks instead, which
// it calls for malloc, calloc, realloc, the aligned variants and operator new alike.
#include <sanitizer/allocator_interface.h>

namespace {
void on_malloc(const volatile void*, std::size_t) { count_one(); }
void on_free(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace

namespace mcpc::test {
bool allocation_counter_uses_sanitizer_hooks() noexcept { return g_hooks_installed != 0; }
}  // namespace mcpc::test
#else
namespace mcpc::test {
bool allocation_counter_uses_sanitizer_hooks() noexcept { return false; }
}  // namespace mcpc::test

extern "C" {
void* malloc(std::size_t size) {
  count_one();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count_one();
  return __libc_calloc(n, size);
}
void* realloc(void* ptr, std::size_t size) {
  count_one();
  return __libc_realloc(ptr, size);
}
void free(void* ptr) { __libc_free(ptr); }
void* memalign(std::size_t alignment, std::size_t size) {
  count_one();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count_one();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count_one();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}
#endif
