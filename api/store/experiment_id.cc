#include "api/store/experiment_id.h"

#include <sys/random.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace coevo::api {
namespace {

constexpr int kBytes = kExperimentIdRandomBits / 8;
constexpr std::size_t kPrefixBytes = sizeof(kExperimentIdPrefix) - 1;

}  // namespace

absl::StatusOr<std::string> NewExperimentId() {
  unsigned char bytes[kBytes];
  std::size_t got = 0;
  while (got < sizeof(bytes)) {
    // The urandom source, which blocks only until the kernel's pool was first initialized.
    const ssize_t n = getrandom(bytes + got, sizeof(bytes) - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      return absl::UnavailableError(absl::StrCat("experiment id: cannot read the system's randomness: ",
                                                 std::strerror(errno)));
    }
    got += static_cast<std::size_t>(n);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id = kExperimentIdPrefix;
  for (unsigned char b : bytes) {
    id.push_back(kHex[b >> 4]);
    id.push_back(kHex[b & 15]);
  }
  return id;
}

bool IsRandomExperimentId(absl::string_view id) {
  if (id.size() != kPrefixBytes + 2 * kBytes || id.substr(0, kPrefixBytes) != kExperimentIdPrefix) return false;
  for (char c : id.substr(kPrefixBytes)) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

}  // namespace coevo::api
