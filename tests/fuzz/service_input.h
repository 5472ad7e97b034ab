// The input of the service target (service_fuzzer.cc): a sequence of calls, each a selector byte
// (which RPC, `Rpc` below, modulo their number), a 16-bit little-endian length and that many bytes
// of the serialized request, as gRPC hands them to the server. An experiment_id "@N" names the
// N-th experiment this input created (modulo their number), whatever ids the server gives.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace coevo::fuzz {

enum class Rpc : std::uint8_t {
  kCreateExperiment,
  kGetExperiment,
  kListExperiments,
  kCancelExperiment,
  kDeleteExperiment,
  kAsk,
  kAskPairs,
  kTell,
  kEvaluate,
  kGetBest,
  kPropose,
  kGetProposalResults,
  kCount,  // Run and Watch stream through a ServerWriter that only a live call has: not here
};

struct Call {
  Rpc rpc;
  std::string request;  // serialized
};

inline constexpr std::size_t kMaxCalls = 16;

inline std::vector<Call> SplitCalls(const std::uint8_t* data, std::size_t size) {
  std::vector<Call> calls;
  std::size_t at = 0;
  while (at + 3 <= size && calls.size() < kMaxCalls) {
    const auto rpc = static_cast<Rpc>(data[at] % static_cast<std::uint8_t>(Rpc::kCount));
    const std::size_t length = std::min<std::size_t>(data[at + 1] | (data[at + 2] << 8), size - at - 3);
    calls.push_back({rpc, std::string(reinterpret_cast<const char*>(data) + at + 3, length)});
    at += 3 + length;
  }
  return calls;
}

inline std::string JoinCalls(const std::vector<Call>& calls) {
  std::string out;
  for (const Call& c : calls) {
    out += static_cast<char>(c.rpc);
    out += static_cast<char>(c.request.size() & 0xff);
    out += static_cast<char>((c.request.size() >> 8) & 0xff);
    out += c.request;
  }
  return out;
}

}  // namespace coevo::fuzz
