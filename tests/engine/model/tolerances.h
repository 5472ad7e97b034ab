// Every numerical tolerance of the model-layer tests, in one place.
#pragma once

namespace coevo::model::testing {

// Exact arithmetic on small numbers (rotations by quarter turns, sums of unit vectors, the
// pose shift): only rounding separates the result from the value written in the test.
inline constexpr double kExact = 1e-12;
// Positions after a chain of rotations by arbitrary angles (forward kinematics), in cm.
inline constexpr double kPositionCm = 1e-9;
// The SAT tolerance the model uses by default (ValidationOptions::overlap_tolerance_cm).
inline constexpr double kOverlapCm = 0.05;
// A Monte Carlo estimate of the half's centroid from kCentroidSamples points: the standard
// error of each coordinate is about 0.55 / sqrt(samples / 2) = 0.0025 cm; this is 4 of them.
inline constexpr int kCentroidSamples = 100000;
inline constexpr double kCentroidMonteCarloCm = 0.01;
// Sample moments of kMomentSamples draws (standard errors about 0.001 to 0.003).
inline constexpr int kMomentSamples = 200000;
inline constexpr double kMeanTolerance = 0.01;
inline constexpr double kVarianceTolerance = 0.02;

}  // namespace coevo::model::testing
