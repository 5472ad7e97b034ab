// The homogeneous distributed controller (engine/model/controller.h): genome layout, the
// forward pass, input scaling, the decision and the refusals.
#include "model/controller.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/model/test_support.h"
#include "engine/model/tolerances.h"

namespace coevo::model {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::kExact;
using testing::StatusIs;

v1::ControllerGenome Genome(int hidden_size, const std::vector<double>& weights) {
  v1::ControllerGenome genome;
  genome.set_hidden_size(hidden_size);
  for (double w : weights) genome.add_weights(w);
  return genome;
}

Controller MakeController(int hidden_size, const std::vector<double>& weights) {
  auto controller = Controller::Create(Genome(hidden_size, weights));
  EXPECT_TRUE(controller.ok()) << controller.status();
  return *std::move(controller);
}

// Hidden size 1: [w1 (3) | b1 | w2 (2) | b2 (2)]. h = tanh(w1 . x + b1); y_o = tanh(w2_o h + b2_o).
// Passes input `k` through: y0 = tanh(tanh(x_k)), and y1 = tanh(b2_1).
Controller PassThrough(int k, double b2_1 = 0) {
  std::vector<double> w(8, 0.0);
  w[k] = 1;      // w1[0][k]
  w[4] = 1;      // w2[0][0]
  w[7] = b2_1;   // b2[1]
  return MakeController(1, w);
}

// y1 fixed at `y1` whatever the inputs (all weights zero but b2[1] = atanh(y1)).
Controller FixedSecondOutput(double y1) {
  std::vector<double> w(8, 0.0);
  w[7] = std::atanh(y1);
  return MakeController(1, w);
}

TEST(ControllerGenomeLength, IsThirtyTwoForThePapersFiveHiddenNeurons) {
  EXPECT_EQ(ControllerGenomeLength(5), 32);
  EXPECT_EQ(ControllerGenomeLength(kDefaultHiddenSize), 32);
}

TEST(ControllerGenomeLength, IsSixTimesTheHiddenSizePlusTwo) {
  for (int h : {1, 2, 3, 10, 64, kMaxHiddenSize}) {
    EXPECT_EQ(ControllerGenomeLength(h), 6 * h + 2) << h;
  }
}

TEST(ControllerForward, MatchesTheDocumentedFormulaForHiddenSizeTwo) {
  // Row-major [ W1 (2 x 3) | b1 (2) | W2 (2 x 2) | b2 (2) ].
  const double W1[2][3] = {{0.3, -0.7, 1.1}, {-0.4, 0.25, 0.9}};
  const double b1[2] = {0.05, -0.2};
  const double W2[2][2] = {{1.5, -0.8}, {0.6, 1.2}};
  const double b2[2] = {0.1, -0.3};
  std::vector<double> weights;
  for (auto& row : W1) weights.insert(weights.end(), row, row + 3);
  weights.insert(weights.end(), b1, b1 + 2);
  for (auto& row : W2) weights.insert(weights.end(), row, row + 2);
  weights.insert(weights.end(), b2, b2 + 2);
  ASSERT_EQ(weights.size(), static_cast<size_t>(ControllerGenomeLength(2)));
  const Controller controller = MakeController(2, weights);
  EXPECT_EQ(controller.hidden_size(), 2);

  const double x[3] = {0.5, -0.25, 0.75};
  double h[2];
  for (int i = 0; i < 2; ++i) {
    h[i] = std::tanh(W1[i][0] * x[0] + W1[i][1] * x[1] + W1[i][2] * x[2] + b1[i]);
  }
  double expected[2];
  for (int o = 0; o < 2; ++o) expected[o] = std::tanh(W2[o][0] * h[0] + W2[o][1] * h[1] + b2[o]);

  double y[2];
  controller.Forward(x, y);
  EXPECT_NEAR(y[0], expected[0], kExact);
  EXPECT_NEAR(y[1], expected[1], kExact);
}

TEST(ControllerForward, MatchesNumbersWorkedOutByHand) {
  // Hidden size 1, x = (0.5, -0.25, 1), w1 = (1, 2, 0.5), b1 = 0:
  //   h  = tanh(0.5 - 0.5 + 0.5) = tanh(0.5)             = 0.46211715726000974
  //   y0 = tanh(1 * h + 0)       = tanh(0.4621171572...)  = 0.4318081805950961
  //   y1 = tanh(-2 * h + 0.5)    = tanh(-0.4242343145...) = -0.40049160766626796
  const Controller controller = MakeController(1, {1, 2, 0.5, 0, 1, -2, 0, 0.5});
  const double x[3] = {0.5, -0.25, 1};
  double y[2];
  controller.Forward(x, y);
  EXPECT_NEAR(y[0], 0.4318081805950961, kExact);
  EXPECT_NEAR(y[1], -0.40049160766626796, kExact);
}

TEST(ControllerForward, WithAllWeightsZeroOutputsZero) {
  const Controller controller = MakeController(5, std::vector<double>(32, 0.0));
  const double x[3] = {1, -1, 0.5};
  double y[2] = {7, 7};
  controller.Forward(x, y);
  EXPECT_EQ(y[0], 0.0);
  EXPECT_EQ(y[1], 0.0);
}

TEST(ControllerDecide, MapsTheFirstOutputToPlusOrMinusOneTwentyDegrees) {
  std::vector<double> w(8, 0.0);
  w[6] = 30;  // b2[0]: y0 = tanh(30), 1 to double precision
  EXPECT_DOUBLE_EQ(MakeController(1, w).Decide(2, 0, 0, 5).target_deg, 120.0);
  w[6] = -30;
  EXPECT_DOUBLE_EQ(MakeController(1, w).Decide(2, 0, 0, 5).target_deg, -120.0);
  w[6] = std::atanh(0.25);
  EXPECT_NEAR(MakeController(1, w).Decide(2, 0, 0, 5).target_deg, 30.0, kExact);
  w[6] = 0;
  EXPECT_EQ(MakeController(1, w).Decide(2, 0, 0, 5).target_deg, 0.0);
}

TEST(ControllerDecide, SecondOutputNearMinusOneChoosesConnectorZero) {
  EXPECT_EQ(FixedSecondOutput(-0.9999999).Decide(1, 0, 0, 5).connector, 0);
  std::vector<double> w(8, 0.0);
  w[7] = -40;  // y1 = -1 exactly in double precision
  EXPECT_EQ(MakeController(1, w).Decide(1, 0, 0, 5).connector, 0);
}

TEST(ControllerDecide, SecondOutputNearPlusOneChoosesConnectorSixNotSeven) {
  EXPECT_EQ(FixedSecondOutput(0.9999999).Decide(1, 0, 0, 5).connector, 6);
  std::vector<double> w(8, 0.0);
  w[7] = 40;  // y1 = 1 exactly: floor((1 + 1) / 2 * 7) = 7, clamped to 6
  EXPECT_EQ(MakeController(1, w).Decide(1, 0, 0, 5).connector, 6);
}

TEST(ControllerDecide, SplitsTheSecondOutputIntoSevenEqualBins) {
  for (int k = 0; k < 7; ++k) {
    // The middle of bin k: (y1 + 1) / 2 * 7 = k + 0.5.
    const double middle = 2.0 * (k + 0.5) / 7.0 - 1.0;
    EXPECT_EQ(FixedSecondOutput(middle).Decide(3, 10, 1, 4).connector, k) << k;
    // Just inside either edge of the bin.
    const double low = 2.0 * (k + 0.01) / 7.0 - 1.0, high = 2.0 * (k + 0.99) / 7.0 - 1.0;
    EXPECT_EQ(FixedSecondOutput(low).Decide(3, 10, 1, 4).connector, k) << k;
    EXPECT_EQ(FixedSecondOutput(high).Decide(3, 10, 1, 4).connector, k) << k;
  }
}

TEST(ControllerDecide, ScalesConnectedFacesBySix) {
  for (int faces = 1; faces <= 6; ++faces) {
    EXPECT_NEAR(PassThrough(0).Decide(faces, 77, 3, 9).target_deg,
                120.0 * std::tanh(std::tanh(faces / 6.0)), kExact)
        << faces;
  }
}

TEST(ControllerDecide, ScalesThePreviousAngleByOneTwenty) {
  for (double angle : {-120.0, -60.0, 0.0, 45.0, 120.0}) {
    EXPECT_NEAR(PassThrough(1).Decide(4, angle, 3, 9).target_deg,
                120.0 * std::tanh(std::tanh(angle / 120.0)), kExact)
        << angle;
  }
}

TEST(ControllerDecide, ScalesTheModuleIdByTheLargestId) {
  // id / max(1, n - 1): 0 for the first module, 1 for the last.
  EXPECT_NEAR(PassThrough(2).Decide(1, 0, 0, 5).target_deg, 0.0, kExact);
  EXPECT_NEAR(PassThrough(2).Decide(1, 0, 2, 5).target_deg, 120.0 * std::tanh(std::tanh(0.5)),
              kExact);
  EXPECT_NEAR(PassThrough(2).Decide(1, 0, 4, 5).target_deg, 120.0 * std::tanh(std::tanh(1.0)),
              kExact);
  EXPECT_NEAR(PassThrough(2).Decide(1, 0, 16, 17).target_deg, 120.0 * std::tanh(std::tanh(1.0)),
              kExact);
}

TEST(ControllerDecide, AOneModuleRobotHasIdInputZeroRatherThanADivisionByZero) {
  const ControllerDecision d = PassThrough(2).Decide(0, 0, 0, 1);
  EXPECT_TRUE(std::isfinite(d.target_deg));
  EXPECT_EQ(d.target_deg, 0.0);
}

TEST(ControllerDecide, EveryModuleRunsTheSameNetworkSoTheSameInputsGiveTheSameDecision) {
  const Controller controller =
      MakeController(2, {0.3, -0.7, 1.1, -0.4, 0.25, 0.9,  // W1
                         0.05, -0.2,                        // b1
                         1.5, -0.8, 0.6, 1.2,               // W2
                         0.1, -0.3});                       // b2
  const ControllerDecision a = controller.Decide(3, 40, 2, 7);
  const ControllerDecision b = controller.Decide(3, 40, 2, 7);
  EXPECT_EQ(a.connector, b.connector);
  EXPECT_EQ(a.target_deg, b.target_deg);
  const double x[3] = {3 / 6.0, 40 / 120.0, 2 / 6.0};
  double y[2];
  controller.Forward(x, y);
  EXPECT_EQ(a.target_deg, 120.0 * y[0]);
  EXPECT_EQ(a.connector, std::min(6, static_cast<int>(std::floor((y[1] + 1) / 2 * 7))));
}

TEST(ControllerCreate, HiddenSizeZeroMeansThePapersFive) {
  auto controller = Controller::Create(Genome(0, std::vector<double>(32, 0.1)));
  ASSERT_TRUE(controller.ok()) << controller.status();
  EXPECT_EQ(controller->hidden_size(), 5);
}

TEST(ControllerCreate, AcceptsTheLargestHiddenSize) {
  auto controller =
      Controller::Create(Genome(kMaxHiddenSize, std::vector<double>(6 * kMaxHiddenSize + 2, 0.01)));
  ASSERT_TRUE(controller.ok()) << controller.status();
  EXPECT_EQ(controller->hidden_size(), kMaxHiddenSize);
}

TEST(ControllerCreate, RefusesAGenomeOfTheWrongLength) {
  EXPECT_THAT(Controller::Create(Genome(5, std::vector<double>(31, 0.0))),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("controller.weights"), HasSubstr("expected 32"),
                             HasSubstr("got 31"))));
  EXPECT_THAT(Controller::Create(Genome(2, std::vector<double>(32, 0.0))),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("controller.weights"), HasSubstr("expected 14"))));
}

TEST(ControllerCreate, RefusesANaNWeight) {
  std::vector<double> w(32, 0.0);
  w[17] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(Controller::Create(Genome(5, w)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("controller.weights[17]")));
}

TEST(ControllerCreate, RefusesAnInfiniteWeight) {
  std::vector<double> w(32, 0.0);
  w[0] = -std::numeric_limits<double>::infinity();
  EXPECT_THAT(Controller::Create(Genome(5, w)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("controller.weights[0]")));
}

TEST(ControllerCreate, RefusesAHiddenSizeAboveTheLimit) {
  EXPECT_THAT(Controller::Create(Genome(kMaxHiddenSize + 1,
                                        std::vector<double>(6 * (kMaxHiddenSize + 1) + 2, 0.0))),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("controller.hidden_size"), HasSubstr("257"))));
  v1::ControllerGenome huge;
  huge.set_hidden_size(4000000000u);
  EXPECT_THAT(Controller::Create(huge),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       AllOf(HasSubstr("controller.hidden_size"), HasSubstr("4000000000"))));
}

}  // namespace
}  // namespace coevo::model
