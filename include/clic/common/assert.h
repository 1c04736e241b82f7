#pragma once
/// CLIC_ASSERT(cond, msg): guards invariants. Active when NDEBUG is not defined (Debug builds) or
/// when CLIC_ENABLE_ASSERTS is defined (the test build). On failure it prints the condition, the
/// message and the location to stderr and aborts: an invariant violation is a bug, not an input error.
#include <cstdio>
#include <cstdlib>

namespace clic::internal {
[[noreturn]] inline void AssertFail(const char* cond, const char* msg, const char* file, int line) {
  std::fprintf(stderr, "CLIC_ASSERT failed: (%s) %s at %s:%d\n", cond, msg, file, line);
  std::abort();
}
}  // namespace clic::internal

#if !defined(NDEBUG) || defined(CLIC_ENABLE_ASSERTS)
#define CLIC_ASSERTS_ENABLED 1
#define CLIC_ASSERT(cond, msg) \
  ((cond) ? static_cast<void>(0) : ::clic::internal::AssertFail(#cond, msg, __FILE__, __LINE__))
#else
#define CLIC_ASSERTS_ENABLED 0
#define CLIC_ASSERT(cond, msg) static_cast<void>(0)
#endif
