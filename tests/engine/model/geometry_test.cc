// The module's geometry (engine/model/geometry.h): face numbering, face frames, the two
// halves, their centroid and the separating-axis overlap test.
#include "model/geometry.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/model/tolerances.h"
#include "model/random.h"

namespace coevo::model {
namespace {

using testing::kCentroidMonteCarloCm;
using testing::kCentroidSamples;
using testing::kExact;
using testing::kMeanTolerance;
using testing::kOverlapCm;

Eigen::Isometry3d Translation(double x, double y, double z) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

bool Near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tolerance) {
  return (a - b).norm() <= tolerance;
}

// Whether any half of a cube placed at `a` overlaps any half of one placed at `b`.
bool CubesOverlap(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  bool any = false;
  for (Half ha : {Half::kA, Half::kB}) {
    for (Half hb : {Half::kA, Half::kB}) any = any || HalvesOverlap(ha, a, hb, b, kOverlapCm);
  }
  return any;
}

TEST(Module, IsATwoCentimetreCubeWithSevenJointsOfPlusMinusOneTwentyDegrees) {
  EXPECT_EQ(kModuleSizeCm, 2.0);
  EXPECT_EQ(kHalfExtentCm, 1.0);
  EXPECT_EQ(kJointLimitDeg, 120.0);
  EXPECT_EQ(kInternalConnector, 0);
}

TEST(Faces, ConnectorsOneToSixAreFacesAndZeroIsNot) {
  EXPECT_FALSE(IsFace(kInternalConnector));
  for (int face = 1; face <= 6; ++face) EXPECT_TRUE(IsFace(face)) << face;
  EXPECT_FALSE(IsFace(7));
  EXPECT_FALSE(IsFace(-1));
  EXPECT_EQ(kConnectorCount, 7);
  EXPECT_EQ(kFaceCount, 6);
}

TEST(Faces, NormalsArePlusXYZForOneTwoThreeAndMinusXYZForFourFiveSix) {
  EXPECT_EQ(FaceNormal(1), Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(FaceNormal(2), Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(FaceNormal(3), Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(FaceNormal(4), Eigen::Vector3d(-1, 0, 0));
  EXPECT_EQ(FaceNormal(5), Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(FaceNormal(6), Eigen::Vector3d(0, 0, -1));
}

TEST(Faces, HalfAOwnsFacesOneTwoThreeAndHalfBOwnsFourFiveSix) {
  for (int face : {1, 2, 3}) EXPECT_EQ(FaceHalf(face), Half::kA) << face;
  for (int face : {4, 5, 6}) EXPECT_EQ(FaceHalf(face), Half::kB) << face;
}

TEST(Faces, EachFaceCentreLiesOnTheSideOfTheCutOfTheHalfThatOwnsIt) {
  for (int face = 1; face <= 6; ++face) {
    const double side = FaceNormal(face).sum() * kHalfExtentCm;  // x + y + z of the centre
    if (FaceHalf(face) == Half::kA) {
      EXPECT_GT(side, 0) << face;
    } else {
      EXPECT_LT(side, 0) << face;
    }
  }
}

TEST(FaceFrame, IsARightHandedOrthonormalFrameWithZTheOutwardNormalAtOneCentimetre) {
  for (int face = 1; face <= 6; ++face) {
    SCOPED_TRACE(face);
    const Eigen::Isometry3d& frame = FaceFrame(face);
    const Eigen::Matrix3d r = frame.linear();
    EXPECT_TRUE((r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), kExact));
    EXPECT_NEAR(r.determinant(), 1.0, kExact);
    EXPECT_TRUE(Near(r.col(2), FaceNormal(face), kExact));
    EXPECT_TRUE(Near(frame.translation(), FaceNormal(face) * kHalfExtentCm, kExact));
    EXPECT_NEAR(frame.translation().norm(), 1.0, kExact);
  }
}

TEST(FaceFrame, XAxisIsTheDocumentedTangent) {
  // faces 1,4: +Y; 2,5: +Z; 3,6: +X.
  const Eigen::Vector3d expected[] = {Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
                                      Eigen::Vector3d::UnitX()};
  for (int face = 1; face <= 6; ++face) {
    EXPECT_TRUE(Near(FaceFrame(face).linear().col(0), expected[(face - 1) % 3], kExact)) << face;
  }
}

TEST(FaceFrame, OppositeFacesShareTheTangentAndHaveOppositeNormals) {
  for (int face = 1; face <= 3; ++face) {
    const Eigen::Matrix3d a = FaceFrame(face).linear(), b = FaceFrame(face + 3).linear();
    EXPECT_TRUE(Near(a.col(0), b.col(0), kExact)) << face;
    EXPECT_TRUE(Near(a.col(2), -b.col(2), kExact)) << face;
  }
}

TEST(HalfVertices, EachHalfHasTenVerticesInsideTheCube) {
  for (Half half : {Half::kA, Half::kB}) {
    const auto& vertices = HalfVertices(half);
    ASSERT_EQ(vertices.size(), 10u);
    for (const auto& v : vertices) {
      EXPECT_LE(v.cwiseAbs().maxCoeff(), kHalfExtentCm + kExact) << v.transpose();
    }
  }
}

TEST(HalfVertices, HalfAIsOnThePositiveSideOfTheCutAndHalfBOnTheNegativeSide) {
  int seam_a = 0, seam_b = 0;
  for (const auto& v : HalfVertices(Half::kA)) {
    EXPECT_GE(v.sum(), -kExact) << v.transpose();
    seam_a += std::abs(v.sum()) <= kExact;
  }
  for (const auto& v : HalfVertices(Half::kB)) {
    EXPECT_LE(v.sum(), kExact) << v.transpose();
    seam_b += std::abs(v.sum()) <= kExact;
  }
  // The hexagonal seam: six vertices on the plane, shared by both halves.
  EXPECT_EQ(seam_a, 6);
  EXPECT_EQ(seam_b, 6);
}

TEST(HalfVertices, TheTwoHalvesTogetherHaveAllEightCubeCornersOnce) {
  int corners = 0;
  for (Half half : {Half::kA, Half::kB}) {
    for (const auto& v : HalfVertices(half)) {
      corners += v.cwiseAbs().isApprox(Eigen::Vector3d::Constant(kHalfExtentCm), kExact);
    }
  }
  EXPECT_EQ(corners, 8);
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      for (int sz : {-1, 1}) {
        const Eigen::Vector3d corner(sx, sy, sz);
        const Half owner = corner.sum() > 0 ? Half::kA : Half::kB;
        bool found = false;
        for (const auto& v : HalfVertices(owner)) found = found || Near(v, corner, kExact);
        EXPECT_TRUE(found) << corner.transpose();
      }
    }
  }
}

TEST(HalfVertices, HalfBIsHalfAReflectedThroughTheCentre) {
  const auto& a = HalfVertices(Half::kA);
  for (const auto& v : HalfVertices(Half::kB)) {
    bool found = false;
    for (const auto& w : a) found = found || Near(v, -w, kExact);
    EXPECT_TRUE(found) << v.transpose();
  }
}

TEST(HalfCentroid, IsThirteenFortyEighthsOfTheDiagonalForHalfAAndItsNegativeForHalfB) {
  const double c = 13.0 / 48.0;
  EXPECT_TRUE(Near(HalfCentroid(Half::kA), Eigen::Vector3d(c, c, c), kExact));
  EXPECT_TRUE(Near(HalfCentroid(Half::kB), Eigen::Vector3d(-c, -c, -c), kExact));
}

TEST(HalfCentroid, AgreesWithAMonteCarloEstimateOverTheCube) {
  Rng rng(DeriveSeed({20140101, 48}));
  Eigen::Vector3d sum_a = Eigen::Vector3d::Zero(), sum_b = Eigen::Vector3d::Zero();
  int count_a = 0, count_b = 0;
  for (int i = 0; i < kCentroidSamples; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    if (p.sum() >= 0) {
      sum_a += p;
      ++count_a;
    } else {
      sum_b += p;
      ++count_b;
    }
  }
  // Each half is half of the cube.
  EXPECT_NEAR(static_cast<double>(count_a) / kCentroidSamples, 0.5, kMeanTolerance);
  const Eigen::Vector3d estimate_a = sum_a / count_a, estimate_b = sum_b / count_b;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(HalfCentroid(Half::kA)[k], estimate_a[k], kCentroidMonteCarloCm) << k;
    EXPECT_NEAR(HalfCentroid(Half::kB)[k], estimate_b[k], kCentroidMonteCarloCm) << k;
  }
}

TEST(HalfCentroid, AgreesWithTheExactMeanOfXPlusYPlusZOverHalfTheCube) {
  // x + y + z over the cube is a sum of three uniforms on [-1, 1]; its density is the
  // Irwin-Hall n = 3 density, f(s) = (3 - s)^2 / 16 on [1, 3] and (3 - s^2) / 8 on [0, 1].
  // E[s | s >= 0] = 2 * integral_0^3 s f(s) ds, integrated exactly here by Simpson's rule
  // (exact for these cubics on each piece).
  auto density = [](double s) { return s <= 1 ? (3 - s * s) / 8 : (3 - s) * (3 - s) / 16; };
  auto simpson = [&](double lo, double hi) {
    const double mid = (lo + hi) / 2;
    return (hi - lo) / 6 *
           (lo * density(lo) + 4 * mid * density(mid) + hi * density(hi));
  };
  const double mean_sum = 2 * (simpson(0, 1) + simpson(1, 3));
  EXPECT_NEAR(mean_sum, 13.0 / 16.0, kExact);
  // By symmetry the centroid is on the diagonal, each coordinate a third of that mean.
  EXPECT_NEAR(HalfCentroid(Half::kA).x(), mean_sum / 3, kExact);
}

TEST(DiagonalAxis, IsTheUnitMainDiagonal) {
  EXPECT_TRUE(Near(DiagonalAxis(), Eigen::Vector3d(1, 1, 1) / std::sqrt(3.0), kExact));
}

TEST(HalfBRotation, ZeroIsTheIdentityAndTheDiagonalIsFixed) {
  EXPECT_TRUE(HalfBRotation(0).matrix().isApprox(Eigen::Matrix4d::Identity(), kExact));
  for (double angle : {-120.0, -45.0, 30.0, 120.0}) {
    const Eigen::Isometry3d r = HalfBRotation(angle);
    EXPECT_TRUE(Near(r * DiagonalAxis(), DiagonalAxis(), kExact)) << angle;
    EXPECT_TRUE(Near(r.translation(), Eigen::Vector3d::Zero(), kExact)) << angle;
  }
}

TEST(HalfBRotation, PlusOneTwentyDegreesTakesFaceFourToFaceFiveAndFiveToSixAndSixToFour) {
  const Eigen::Isometry3d r = HalfBRotation(120);
  EXPECT_TRUE(Near(r.linear() * FaceNormal(4), FaceNormal(5), kExact));
  EXPECT_TRUE(Near(r.linear() * FaceNormal(5), FaceNormal(6), kExact));
  EXPECT_TRUE(Near(r.linear() * FaceNormal(6), FaceNormal(4), kExact));
}

TEST(HalfBRotation, MinusOneTwentyDegreesTakesFaceFourToFaceSix) {
  EXPECT_TRUE(Near(HalfBRotation(-120).linear() * FaceNormal(4), FaceNormal(6), kExact));
}

TEST(HalfBRotation, HalfBLooksTheSameAfterPlusOrMinusOneTwentyDegrees) {
  const auto& vertices = HalfVertices(Half::kB);
  for (double angle : {-120.0, 120.0}) {
    for (const auto& v : vertices) {
      const Eigen::Vector3d turned = HalfBRotation(angle) * v;
      bool found = false;
      for (const auto& w : vertices) found = found || Near(turned, w, kExact);
      EXPECT_TRUE(found) << angle << ": " << turned.transpose();
    }
  }
}

TEST(HalvesOverlap, AHalfOverlapsItselfInTheSamePose) {
  for (Half half : {Half::kA, Half::kB}) {
    EXPECT_TRUE(HalvesOverlap(half, Eigen::Isometry3d::Identity(), half,
                              Eigen::Isometry3d::Identity(), kOverlapCm));
    EXPECT_TRUE(HalvesOverlap(half, Translation(3, -1, 2), half, Translation(3, -1, 2),
                              kOverlapCm));
  }
}

TEST(HalvesOverlap, TheTwoHalvesOfOneModuleTouchAtTheSeamWithoutOverlapping) {
  EXPECT_FALSE(HalvesOverlap(Half::kA, Eigen::Isometry3d::Identity(), Half::kB,
                             Eigen::Isometry3d::Identity(), kOverlapCm));
  EXPECT_FALSE(HalvesOverlap(Half::kA, Eigen::Isometry3d::Identity(), Half::kB, HalfBRotation(60),
                             kOverlapCm));
}

TEST(HalvesOverlap, HalvesOfCubesTwoCentimetresApartFaceToFaceTouchButDoNotOverlap) {
  for (Half a : {Half::kA, Half::kB}) {
    for (Half b : {Half::kA, Half::kB}) {
      EXPECT_FALSE(HalvesOverlap(a, Eigen::Isometry3d::Identity(), b, Translation(2, 0, 0),
                                 kOverlapCm));
      EXPECT_FALSE(HalvesOverlap(a, Eigen::Isometry3d::Identity(), b, Translation(0, 0, -2),
                                 kOverlapCm));
    }
  }
}

TEST(HalvesOverlap, HalvesOfCubesOneCentimetreApartOverlap) {
  // Half A of the cube at the origin reaches x = 1 (face 1); half B of the cube at x = 1 reaches
  // back to x = 0 (face 4): the point (0.5, 0, 0) is inside both.
  EXPECT_TRUE(HalvesOverlap(Half::kA, Eigen::Isometry3d::Identity(), Half::kB,
                            Translation(1, 0, 0), kOverlapCm));
  EXPECT_TRUE(HalvesOverlap(Half::kB, Translation(1, 0, 0), Half::kA,
                            Eigen::Isometry3d::Identity(), kOverlapCm));
}

TEST(HalvesOverlap, TheCutPlaneSeparatesHalvesEvenWhereTheirCubesOverlap) {
  // Cubes at the origin and at (1.5, 1.5, 1.5) share the corner region [0.5, 1]^3, where
  // x + y + z is between 1.5 and 3: it belongs to half A of the first cube (sum >= 0) and to
  // half B of the second (sum <= 4.5), and to neither of the other two halves.
  const Eigen::Isometry3d shifted = Translation(1.5, 1.5, 1.5);
  const Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(HalvesOverlap(Half::kA, origin, Half::kB, shifted, kOverlapCm));
  EXPECT_FALSE(HalvesOverlap(Half::kA, origin, Half::kA, shifted, kOverlapCm));
  EXPECT_FALSE(HalvesOverlap(Half::kB, origin, Half::kA, shifted, kOverlapCm));
  EXPECT_FALSE(HalvesOverlap(Half::kB, origin, Half::kB, shifted, kOverlapCm));
}

TEST(HalvesOverlap, PenetrationShallowerThanTheToleranceDoesNotCount) {
  // Cubes 1.97 cm apart face to face interpenetrate by 0.03 cm: less than the default
  // tolerance of 0.05 cm, more than a tolerance of 0.01 cm.
  EXPECT_FALSE(HalvesOverlap(Half::kA, Eigen::Isometry3d::Identity(), Half::kB,
                             Translation(1.97, 0, 0), kOverlapCm));
  EXPECT_TRUE(HalvesOverlap(Half::kA, Eigen::Isometry3d::Identity(), Half::kB,
                            Translation(1.97, 0, 0), 0.01));
}

TEST(HalvesOverlap, ACubeTurnedFortyFiveDegreesAboutZReachesTheSquareRootOfTwoAlongX) {
  const Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  auto turned_at = [](double x) {
    Eigen::Isometry3d t = Translation(x, 0, 0);
    t.rotate(Eigen::AngleAxisd(DegToRad(45), Eigen::Vector3d::UnitZ()));
    return t;
  };
  // Its leading edge is at x - sqrt(2); the origin cube's face is at x = 1.
  EXPECT_FALSE(CubesOverlap(origin, turned_at(1 + std::sqrt(2.0) + 0.1)));
  EXPECT_TRUE(CubesOverlap(origin, turned_at(1 + std::sqrt(2.0) - 0.3)));
  // Axis-aligned at the same distance the cubes would be well apart.
  EXPECT_FALSE(CubesOverlap(origin, Translation(1 + std::sqrt(2.0) - 0.3, 0, 0)));
}

TEST(HalvesOverlap, CrossedEdgesAreSeparatedAlongTheirCommonPerpendicular) {
  // One cube turned 45 degrees about z, its leading edge (along z) at x = sqrt(2); the other
  // turned 45 degrees about y, its leading edge (along y) at x = centre - sqrt(2). Only the
  // cross product of the two edges, the x axis, separates them: no face normal of either
  // cube does.
  Eigen::Isometry3d about_z = Eigen::Isometry3d::Identity();
  about_z.rotate(Eigen::AngleAxisd(DegToRad(45), Eigen::Vector3d::UnitZ()));
  auto about_y_at = [](double x) {
    Eigen::Isometry3d t = Translation(x, 0, 0);
    t.rotate(Eigen::AngleAxisd(DegToRad(45), Eigen::Vector3d::UnitY()));
    return t;
  };
  EXPECT_FALSE(CubesOverlap(about_z, about_y_at(2 * std::sqrt(2.0) + 0.1)));
  EXPECT_TRUE(CubesOverlap(about_z, about_y_at(2 * std::sqrt(2.0) - 0.2)));
}

TEST(Angles, DegreesAndRadiansConvertBothWays) {
  EXPECT_NEAR(DegToRad(180), 3.14159265358979323846, kExact);
  EXPECT_NEAR(RadToDeg(DegToRad(-73.5)), -73.5, kExact);
}

TEST(Angles, WrapDegBringsAnglesIntoMinusOneEightyToOneEighty) {
  EXPECT_DOUBLE_EQ(WrapDeg(0), 0);
  EXPECT_DOUBLE_EQ(WrapDeg(190), -170);
  EXPECT_DOUBLE_EQ(WrapDeg(-190), 170);
  EXPECT_DOUBLE_EQ(WrapDeg(180), -180);
  EXPECT_DOUBLE_EQ(WrapDeg(-180), -180);
  EXPECT_DOUBLE_EQ(WrapDeg(720 + 45), 45);
  EXPECT_DOUBLE_EQ(WrapDeg(-450), -90);
}

}  // namespace
}  // namespace coevo::model
