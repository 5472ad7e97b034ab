// Geometry of one Molecube-like module, fixed here and nowhere else (docs/ROBOT.md).
//
// A module is a 2 cm cube centred on its frame's origin, cut in two halves by the plane
// x + y + z = 0, perpendicular to the main diagonal d = (1,1,1)/sqrt(3). Half A is the side
// x + y + z >= 0, half B the other. Faces are numbered 1..6:
//   1 = +X, 2 = +Y, 3 = +Z (centres on half A),  4 = -X, 5 = -Y, 6 = -Z (centres on half B).
// Connector 0 is the internal joint: half B turned about d against half A. Connectors 1..6 turn
// whatever is attached to face 1..6 about that face's outward normal.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Geometry>

namespace coevo::model {

inline constexpr double kModuleSizeCm = 2.0;
inline constexpr double kHalfExtentCm = kModuleSizeCm / 2;
inline constexpr double kJointLimitDeg = 120.0;
inline constexpr int kConnectorCount = 7;  // 0 internal, 1..6 faces
inline constexpr int kFaceCount = 6;
inline constexpr int kInternalConnector = 0;

enum class Half { kA = 0, kB = 1 };

bool IsFace(int connector);
Half FaceHalf(int face);
Eigen::Vector3d FaceNormal(int face);  // outward, in the module frame at zero angles
// The face's frame in its half's frame: origin at the face centre, z the outward normal, x a
// fixed tangent (faces 1,4: +Y; 2,5: +Z; 3,6: +X).
const Eigen::Isometry3d& FaceFrame(int face);
Eigen::Vector3d DiagonalAxis();
// The pose of half B in the module frame for internal angle `angle_deg` (half A is the frame).
Eigen::Isometry3d HalfBRotation(double angle_deg);

// The ten vertices of a half in its own frame (the module frame at zero internal angle).
const std::vector<Eigen::Vector3d>& HalfVertices(Half half);
// The centroid of a half: (13/48)(1,1,1) cm for A, its negative for B.
Eigen::Vector3d HalfCentroid(Half half);

// Separating-axis test between two placed halves: true when they overlap by more than
// `tolerance_cm` along every candidate axis.
bool HalvesOverlap(Half half_a, const Eigen::Isometry3d& pose_a, Half half_b,
                   const Eigen::Isometry3d& pose_b, double tolerance_cm);

double DegToRad(double deg);
// An angle brought into [-180, 180).
double WrapDeg(double deg);
double RadToDeg(double rad);

}  // namespace coevo::model
