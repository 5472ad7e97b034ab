// Numbers and physics as a study's tables print them.
#pragma once

#include <string>
#include <vector>

#include "coevo/v1/sim.pb.h"

namespace coevo::study {

// "median [first quartile, third quartile]" in `format`, or "-" for no values.
std::string MedianIqr(const std::vector<double>& v, const char* format = "%.2f");

// `value` in `format`, or "-" when it is NaN; a value that prints as zero prints without a minus.
std::string Format(double value, const char* format);

// A duration for a reader, rounded as an estimate is: "4.2 hours", "12 minutes", "40 seconds" (each
// unit up to 90 of the one below it: "80 seconds", "75 minutes").
std::string ApproximateDuration(double seconds);

// The physics of a study's runs in one line, as its tables print them.
std::string PhysicsLine(const v1::SimulationParams& p);

// What the check physics changes of `p` (sim::CheckParams), in one line.
std::string CheckPhysicsLine(const v1::SimulationParams& p);

// `target` relative to the directory `from_dir`, for links in a markdown file there.
std::string RelativeTo(const std::string& target, const std::string& from_dir);

}  // namespace coevo::study
