#pragma once
// Property sweeps run a tenth of their cases under the sanitizers, which are
// 10-50x slower: there they look for memory errors and undefined behaviour on
// every code path; the statistics (fractions, worst cases) are the release
// build's to check, over the full sweep.

namespace mecanum::testing {

#ifdef MECANUM_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

/// n cases, or n / 10 (at least 1) under the sanitizers.
constexpr int sweep(int n) {
  return kSanitized ? (n / 10 > 0 ? n / 10 : 1) : n;
}

}  // namespace mecanum::testing
