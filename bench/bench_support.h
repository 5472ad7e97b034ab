// What the benchmarks share: dying with a status, a quantile of samples, a fresh database path.
// Benchmarks print figures; none of this checks anything.
#pragma once

#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace coevo::bench {

// Prints "WHAT: MESSAGE" and ends the benchmark with status 1.
[[noreturn]] inline void Die(const char* what, const absl::Status& status) {
  std::fprintf(stderr, "%s: %s\n", what, std::string(status.message()).c_str());
  std::exit(1);
}

// The q-quantile of `v` (0: the least, 0.5: the median, 1: the greatest), the nearest sample; 0
// for none.
inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

// A database file in a fresh temporary directory.
inline std::string TempDb() {
  char tmpl[] = "/tmp/coevo-bench-XXXXXX";
  if (::mkdtemp(tmpl) == nullptr) Die("mkdtemp", absl::InternalError("cannot make a temporary directory"));
  return std::string(tmpl) + "/coevo.db";
}

}  // namespace coevo::bench
