// Small statistics for studies: medians and rank correlation. Written here because each is a few
// lines and no Debian C++ library offers them without a large dependency.
#pragma once

#include <vector>

namespace coevo::api {

// The median (mean of the two middle values for an even count); 0 for no values.
double Median(std::vector<double> values);

// Ranks from 1 to n, ties given the mean of the ranks they span.
std::vector<double> Ranks(const std::vector<double>& values);

// Spearman's rank correlation (Pearson's correlation of the ranks, ties averaged), in [-1, 1].
// NaN when fewer than two values or when either side is constant.
double SpearmanRho(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace coevo::api
