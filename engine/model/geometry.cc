#include "model/geometry.h"

#include <cassert>
#include <cmath>
#include <limits>

namespace coevo::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d MakeFaceFrame(int face) {
  const Eigen::Vector3d z = FaceNormal(face);
  Eigen::Vector3d x;
  switch ((face - 1) % 3) {
    case 0: x = Eigen::Vector3d::UnitY(); break;
    case 1: x = Eigen::Vector3d::UnitZ(); break;
    default: x = Eigen::Vector3d::UnitX(); break;
  }
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.linear() = r;
  frame.translation() = z * kHalfExtentCm;
  return frame;
}

std::vector<Eigen::Vector3d> MakeHalfVertices(Half half) {
  const double s = half == Half::kA ? 1.0 : -1.0;
  const double h = kHalfExtentCm;
  std::vector<Eigen::Vector3d> v;
  // The four cube corners on this side of the cut...
  v.emplace_back(s * h, s * h, s * h);
  v.emplace_back(s * h, s * h, -s * h);
  v.emplace_back(s * h, -s * h, s * h);
  v.emplace_back(-s * h, s * h, s * h);
  // ...and the six vertices of the hexagonal seam, on the midpoints of cube edges.
  v.emplace_back(h, -h, 0);
  v.emplace_back(h, 0, -h);
  v.emplace_back(0, h, -h);
  v.emplace_back(-h, h, 0);
  v.emplace_back(-h, 0, h);
  v.emplace_back(0, -h, h);
  return v;
}

// Face normals and edge directions of a half, in its own frame (both halves share them).
const std::array<Eigen::Vector3d, 4>& HalfFaceNormals() {
  static const std::array<Eigen::Vector3d, 4> n = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                                   Eigen::Vector3d::UnitZ(), DiagonalAxis()};
  return n;
}
const std::array<Eigen::Vector3d, 6>& HalfEdgeDirections() {
  static const std::array<Eigen::Vector3d, 6> e = {
      Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
      Eigen::Vector3d(1, -1, 0).normalized(), Eigen::Vector3d(1, 0, -1).normalized(),
      Eigen::Vector3d(0, 1, -1).normalized()};
  return e;
}

}  // namespace

double DegToRad(double deg) { return deg * kPi / 180.0; }
double RadToDeg(double rad) { return rad * 180.0 / kPi; }
double WrapDeg(double deg) {
  double w = std::fmod(deg + 180.0, 360.0);
  if (w < 0) w += 360.0;
  return w - 180.0;
}

bool IsFace(int connector) { return connector >= 1 && connector <= kFaceCount; }

Half FaceHalf(int face) {
  assert(IsFace(face));
  return face <= 3 ? Half::kA : Half::kB;
}

Eigen::Vector3d FaceNormal(int face) {
  assert(IsFace(face));
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[(face - 1) % 3] = face <= 3 ? 1.0 : -1.0;
  return n;
}

const Eigen::Isometry3d& FaceFrame(int face) {
  static const std::array<Eigen::Isometry3d, kFaceCount> frames = {
      MakeFaceFrame(1), MakeFaceFrame(2), MakeFaceFrame(3),
      MakeFaceFrame(4), MakeFaceFrame(5), MakeFaceFrame(6)};
  assert(IsFace(face));
  return frames[face - 1];
}

Eigen::Vector3d DiagonalAxis() { return Eigen::Vector3d(1, 1, 1).normalized(); }

Eigen::Isometry3d HalfBRotation(double angle_deg) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(DegToRad(angle_deg), DiagonalAxis()).toRotationMatrix();
  return t;
}

const std::vector<Eigen::Vector3d>& HalfVertices(Half half) {
  static const std::vector<Eigen::Vector3d> a = MakeHalfVertices(Half::kA);
  static const std::vector<Eigen::Vector3d> b = MakeHalfVertices(Half::kB);
  return half == Half::kA ? a : b;
}

Eigen::Vector3d HalfCentroid(Half half) {
  const double c = 13.0 / 48.0 * kHalfExtentCm;
  return half == Half::kA ? Eigen::Vector3d(c, c, c) : Eigen::Vector3d(-c, -c, -c);
}

bool HalvesOverlap(Half half_a, const Eigen::Isometry3d& pose_a, Half half_b,
                   const Eigen::Isometry3d& pose_b, double tolerance_cm) {
  std::array<Eigen::Vector3d, 10> va, vb;
  const auto& la = HalfVertices(half_a);
  const auto& lb = HalfVertices(half_b);
  for (int i = 0; i < 10; ++i) {
    va[i] = pose_a * la[i];
    vb[i] = pose_b * lb[i];
  }
  auto separated_along = [&](const Eigen::Vector3d& axis) {
    const double norm = axis.norm();
    if (norm < 1e-9) return false;
    const Eigen::Vector3d u = axis / norm;
    double min_a = std::numeric_limits<double>::infinity(), max_a = -min_a;
    double min_b = min_a, max_b = -min_a;
    for (int i = 0; i < 10; ++i) {
      const double pa = u.dot(va[i]), pb = u.dot(vb[i]);
      min_a = std::min(min_a, pa); max_a = std::max(max_a, pa);
      min_b = std::min(min_b, pb); max_b = std::max(max_b, pb);
    }
    const double overlap = std::min(max_a, max_b) - std::max(min_a, min_b);
    return overlap <= tolerance_cm;
  };
  for (const auto& n : HalfFaceNormals()) {
    if (separated_along(pose_a.linear() * n) || separated_along(pose_b.linear() * n)) return false;
  }
  for (const auto& ea : HalfEdgeDirections()) {
    for (const auto& eb : HalfEdgeDirections()) {
      if (separated_along((pose_a.linear() * ea).cross(pose_b.linear() * eb))) return false;
    }
  }
  return true;
}

}  // namespace coevo::model
