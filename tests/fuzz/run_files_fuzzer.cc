// Run directories as `coevo plot`, `paper` and `compare` read them back: the bytes up to the first
// NUL are summary.json, the rest history.csv, read by study::ParseRunCurve (ReadRunCurve's parser).
//
// Checks: no crash, leak or undefined behaviour; an error has a documented code and a message; a
// curve that is read has a point per generation, every one finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "api/study/run_files.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace coevo;
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  if (nul == std::string::npos) return 0;
  auto curve = study::ParseRunCurve("run", input.substr(0, nul), input.substr(nul + 1));
  fuzz::CheckError(curve.status(), "ParseRunCurve");
  if (!curve.ok()) return 0;
  fuzz::Check(!curve->best.empty() && curve->best.size() == curve->best_so_far.size() &&
                  curve->best.size() == curve->evaluations.size(),
              "a curve without a point per generation");
  fuzz::Check(curve->best.size() < size, "a curve of more generations than the history has rows");
  for (std::size_t g = 0; g < curve->best.size(); ++g) {
    fuzz::Check(std::isfinite(curve->best[g]) && std::isfinite(curve->best_so_far[g]),
                "a curve point that is not finite");
  }
  return 0;
}
