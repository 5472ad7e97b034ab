#include "sim/bullet_hinge_world.h"

#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "model/geometry.h"
#include "sim/bullet_common.h"
#include "sim/bullet_neighbour_filter.h"
#include "sim/world.h"

namespace coevo::sim {
namespace {

using model::Half;

constexpr double kNcmToKgCm2PerS2 = 100.0;  // 1 N*cm = 100 kg*cm^2/s^2

using bullet::FromBt;
using bullet::ToBt;

// Bullet's narrowphase runs GJK for every pair whose axis-aligned boxes overlap, and the boxes of
// rotated halves overlap far more often than the halves come near each other: in spider17 about
// 80 such pairs a step, of which about 11 touch. This dispatcher skips the narrowphase of a pair
// that provably has no contact point to add or keep, and empties its manifold, which is what the
// full test concludes:
//  - bounding spheres: two halves farther apart than twice a half's reach (a half whose centroid
//    is higher than its reach, for the ground);
//  - coherence: two halves whose distance GJK measured at D, and whose points have moved by less
//    than the slack D - 2 * threshold since (a bound from the centroids' displacement and the
//    rotations' chords), are still apart; a pair found near is measured again 8 steps later.
// A pair seen for the first time always takes the full test, so that its algorithm and manifold
// are created in the same order as without the shortcuts: results are bit-identical to Bullet's
// own narrowphase (sim_world_test checks it); only the work differs.
class HalfDispatcher : public btCollisionDispatcher {
 public:
  // radius_cm: a half's bounding radius about its centroid (the body origin), margin included;
  // threshold_cm: the contact breaking threshold of two halves.
  // bodies: the number of half bodies (user index 2 of each); coherence is kept for up to
  // kMaxCoherentBodies of them, a table over all pairs.
  HalfDispatcher(btCollisionConfiguration* configuration, int bodies, double radius_cm, double threshold_cm,
                 bool shortcuts)
      : btCollisionDispatcher(configuration),
        radius_(radius_cm),
        threshold_(threshold_cm),
        reach_(btScalar(radius_cm + threshold_cm + 1e-3)) {
    if (!shortcuts) return;
    setNearCallback(&HalfDispatcher::NearCallback);
    if (bodies <= kMaxCoherentBodies) {
      coherence_.resize(std::size_t(bodies) * (bodies - 1) / 2);
      rotations_.resize(bodies);
    }
  }

  void NextStep() { ++step_; }

 private:
  // What GJK last said about a pair of bodies.
  struct Coherence {
    std::int64_t recheck_step = -1;  // near: take the full test until this step
    double slack = -1;               // apart: by this much more than needed, at these poses
    btVector3 origin_a, origin_b;
    btQuaternion rotation_a, rotation_b;
  };

  // The pair's manifolds, in an array reused from call to call (no allocation per pair and step).
  const btManifoldArray& Manifolds(btBroadphasePair& pair) {
    manifolds_.resize(0);  // keeps its capacity
    pair.m_algorithm->getAllContactManifolds(manifolds_);
    return manifolds_;
  }

  void Empty(btBroadphasePair& pair) {
    const btManifoldArray& manifolds = Manifolds(pair);
    for (int i = 0; i < manifolds.size(); ++i) manifolds[i]->clearManifold();
  }

  // A body's orientation at this step, computed once per body and step (bodies move only inside
  // stepSimulation, after its collision detection, and NextStep follows every stepSimulation).
  const btQuaternion& Rotation(const btCollisionObject* body) {
    Pose& pose = rotations_[body->getUserIndex2()];
    if (pose.step != step_) {
      pose.rotation = body->getWorldTransform().getRotation();
      pose.step = step_;
    }
    return pose.rotation;
  }

  // An upper bound on how far any point of a body moved between two poses.
  double Moved(const btVector3& origin0, const btQuaternion& rotation0, const btCollisionObject* body) {
    const btQuaternion r = rotation0.inverse() * Rotation(body);
    const double chord = 2.0 * std::sqrt(double(r.x()) * r.x() + double(r.y()) * r.y() + double(r.z()) * r.z());
    return double((body->getWorldTransform().getOrigin() - origin0).length()) + chord * radius_;
  }

  // The distance between two halves' surfaces (margins included), or -1 if they touch or overlap.
  static double Distance(const btCollisionObject* a, const btCollisionObject* b) {
    struct Closest : btDiscreteCollisionDetectorInterface::Result {
      double distance = -1;
      void setShapeIdentifiersA(int, int) override {}
      void setShapeIdentifiersB(int, int) override {}
      void addContactPoint(const btVector3&, const btVector3&, btScalar depth) override { distance = depth; }
    } closest;
    btVoronoiSimplexSolver simplex;
    btGjkPairDetector gjk(static_cast<const btConvexShape*>(a->getCollisionShape()),
                          static_cast<const btConvexShape*>(b->getCollisionShape()), &simplex, nullptr);
    btGjkPairDetector::ClosestPointInput input;
    input.m_transformA = a->getWorldTransform();
    input.m_transformB = b->getWorldTransform();
    gjk.getClosestPoints(input, closest, nullptr);
    return closest.distance > 0 ? closest.distance : -1;
  }

  // True if the pair's manifold holds contact points from its last full test.
  bool Touching(btBroadphasePair& pair) {
    const btManifoldArray& manifolds = Manifolds(pair);
    for (int i = 0; i < manifolds.size(); ++i) {
      if (manifolds[i]->getNumContacts() > 0) return true;
    }
    return false;
  }

  // True if the pair's full test would find no contact point.
  bool Apart(btBroadphasePair& pair, const btCollisionObject* a, const btCollisionObject* b) {
    const bool a_ground = a->getUserIndex() < 0, b_ground = b->getUserIndex() < 0;
    if (a_ground && b_ground) return false;
    if (a_ground || b_ground) return (a_ground ? b : a)->getWorldTransform().getOrigin().z() > reach_;
    const btTransform& ta = a->getWorldTransform();
    const btTransform& tb = b->getWorldTransform();
    if ((ta.getOrigin() - tb.getOrigin()).length2() > 4 * reach_ * reach_) return true;
    if (coherence_.empty()) return false;
    if (a->getUserIndex2() < b->getUserIndex2()) std::swap(a, b);
    const std::size_t i = a->getUserIndex2(), j = b->getUserIndex2();  // i > j
    Coherence& c = coherence_[i * (i - 1) / 2 + j];
    if (c.slack > 0 &&
        Moved(c.origin_a, c.rotation_a, a) + Moved(c.origin_b, c.rotation_b, b) < c.slack) {
      return true;
    }
    if (step_ < c.recheck_step) return false;
    // A pair in contact at the last step is near: no need to measure it (the full test decides).
    if (Touching(pair)) {
      c.slack = -1;
      c.recheck_step = step_ + 8;
      return false;
    }
    const double d = Distance(a, b);
    // Points that survive a manifold refresh are within sqrt(2) thresholds: keep two, plus the
    // tolerance of GJK's single-precision result.
    const double slack = d - 2 * threshold_ - 1e-3 - 1e-3 * d;
    if (slack <= 0) {
      c.slack = -1;
      c.recheck_step = step_ + 8;
      return false;
    }
    c.slack = slack;
    c.origin_a = a->getWorldTransform().getOrigin();
    c.origin_b = b->getWorldTransform().getOrigin();
    c.rotation_a = Rotation(a);
    c.rotation_b = Rotation(b);
    return true;
  }

  static void NearCallback(btBroadphasePair& pair, btCollisionDispatcher& dispatcher, const btDispatcherInfo& info) {
    auto& self = static_cast<HalfDispatcher&>(dispatcher);
    if (pair.m_algorithm != nullptr &&
        self.Apart(pair, static_cast<const btCollisionObject*>(pair.m_pProxy0->m_clientObject),
                   static_cast<const btCollisionObject*>(pair.m_pProxy1->m_clientObject))) {
      return self.Empty(pair);
    }
    btCollisionDispatcher::defaultNearCallback(pair, dispatcher, info);
  }

  double radius_, threshold_;
  btScalar reach_;
  std::int64_t step_ = 0;
  static constexpr int kMaxCoherentBodies = 256;
  std::vector<Coherence> coherence_;  // pair (i, j), i > j, at i * (i - 1) / 2 + j
  struct Pose {
    std::int64_t step = -1;
    btQuaternion rotation;
  };
  std::vector<Pose> rotations_;  // by body (user index 2)
  btManifoldArray manifolds_;
};

// Bullet's world without continuous collision detection's per-step prediction: no body here has a
// CCD motion threshold, so Bullet's createPredictiveContacts only predicts every body's transform
// to throw it away (about 1% of a spider17 evaluation); what it does observe (no predictive
// manifolds, every hit fraction 1) stays.
class CoevoDynamicsWorld : public btDiscreteDynamicsWorld {
 public:
  using btDiscreteDynamicsWorld::btDiscreteDynamicsWorld;

 protected:
  void createPredictiveContacts(btScalar) override {
    releasePredictiveContacts();
    for (int i = 0; i < m_nonStaticRigidBodies.size(); ++i) m_nonStaticRigidBodies[i]->setHitFraction(1);
  }
};

// A connection hinge's angle is the sum of its two connectors' angles plus the mating
// orientation, so it ranges over 480 degrees: more than a hinge's measured angle, which wraps at
// +-180. The world therefore tracks it unwrapped and keeps the hinge's frame A turned to the
// angle of the last step, so that the measured angle is the small change since then and the
// nearer of the two limits can be given to Bullet as a hard limit (a motor weaker than the load
// cannot be pushed past it either).
// A limit further than this is out of one step's reach (and within the +-pi a measured angle spans).
constexpr double kRecentredLimitRad = 3.0;
// Hard stops: the whole range (Bullet's default softness 0.9 starts braking short of the stop) and
// a strong correction of an overshoot (Bullet's default bias 0.3 let a strong servo push 2 degrees
// through).
constexpr btScalar kLimitSoftness = 1.0f;
constexpr btScalar kLimitBias = 0.8f;

struct Joint {
  btHingeConstraint* hinge;
  int module_a, connector_a;  // connector_a 0: internal joint of module_a
  int module_b, connector_b;  // connection joints only
  double orientation_rad;
  bool connection;            // a connection hinge: angle tracked unwrapped, frame A recentred
  double angle_rad;           // connection: the unwrapped angle at the last recentring
  btTransform frame_a;        // connection: frame A at angle 0, in body A
};

}  // namespace

// Members in creation order: destruction runs in reverse, as Bullet requires.
struct BulletHingeWorld::Impl {
  v1::SimulationParams params;
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<HalfDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<NeighbourFilter> filter;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  bullet::Ground ground;
  std::unique_ptr<btConvexHullShape> half_shape[2];
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<std::unique_ptr<btHingeConstraint>> hinges;
  std::vector<Joint> joints;
  double max_impulse = 0;
  double peak_contact_impulse = 0;

  ~Impl() {
    if (!world) return;
    for (auto& h : hinges) world->removeConstraint(h.get());
    for (auto& b : bodies) world->removeRigidBody(b.get());
    if (ground.body) world->removeRigidBody(ground.body.get());
  }

  // The connection's unwrapped angle now: the last one plus the measured change since.
  static double ConnectionAngleRad(const Joint& j) { return j.angle_rad + double(j.hinge->getHingeAngle()); }

  // Turns frame A to the connection's present angle and gives Bullet the limits relative to it.
  void Recentre(Joint& j, double angle_rad) const {
    j.angle_rad = angle_rad;
    const btTransform turn(btQuaternion(btVector3(0, 0, 1), btScalar(angle_rad)));
    j.hinge->setFrames(j.frame_a * turn, j.hinge->getFrameOffsetB());
    const double limit = model::DegToRad(2 * model::kJointLimitDeg);
    const double low = std::max(j.orientation_rad - limit - angle_rad, -kRecentredLimitRad);
    const double high = std::min(j.orientation_rad + limit - angle_rad, kRecentredLimitRad);
    j.hinge->setLimit(btScalar(std::min(low, high)), btScalar(std::max(low, high)), kLimitSoftness, kLimitBias);
  }
};

BulletHingeWorld::BulletHingeWorld(const model::Robot& robot, std::unique_ptr<Impl> impl)
    : World(robot), impl_(std::move(impl)) {}
BulletHingeWorld::~BulletHingeWorld() = default;

std::unique_ptr<BulletHingeWorld> BulletHingeWorld::Build(const model::Robot& robot, const model::Pose& pose,
                                                          const v1::SimulationParams& params,
                                                          const BuildOptions& options) {
  auto w = std::make_unique<Impl>();
  w->params = params;
  w->configuration = std::make_unique<btDefaultCollisionConfiguration>();
  const double margin = params.collision_margin_cm();
  const double radius = bullet::MakeHalfHulls(margin, w->half_shape);
  // The contact breaking threshold that Bullet derives for the shape.
  const double threshold = w->half_shape[0]->getContactBreakingThreshold(gContactBreakingThreshold);
  w->dispatcher =
      std::make_unique<HalfDispatcher>(w->configuration.get(), 2 * robot.module_count(), radius + margin, threshold,
                                       options.narrowphase_shortcuts);
  w->broadphase = std::make_unique<btDbvtBroadphase>();
  w->filter = std::make_unique<NeighbourFilter>(robot, params.self_collision());
  w->broadphase->getOverlappingPairCache()->setOverlapFilterCallback(w->filter.get());
  w->solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  w->world = std::make_unique<CoevoDynamicsWorld>(w->dispatcher.get(), w->broadphase.get(), w->solver.get(),
                                                  w->configuration.get());
  bullet::ConfigureWorld(*w->world, params);
  bullet::AddGround(*w->world, params, &w->ground);

  const double half_mass = params.module_mass_kg() / 2;
  btVector3 inertia[2];
  for (int h = 0; h < 2; ++h) w->half_shape[h]->calculateLocalInertia(btScalar(half_mass), inertia[h]);
  const Eigen::Vector3d lift(0, 0, margin + params.drop_height_cm());
  std::vector<btTransform> body_frames;
  for (int i = 0; i < 2 * robot.module_count(); ++i) {
    const Half h = i % 2 == 0 ? Half::kA : Half::kB;
    Eigen::Isometry3d frame = pose.halves[i];
    frame.pretranslate(lift);
    frame.translate(model::HalfCentroid(h));
    body_frames.push_back(ToBt(frame));
    // No motion state: poses are read from the bodies, and Bullet then skips copying every pose
    // into one after each step.
    btRigidBody::btRigidBodyConstructionInfo ci(btScalar(half_mass), nullptr,
                                                w->half_shape[static_cast<int>(h)].get(), inertia[i % 2]);
    ci.m_startWorldTransform = body_frames.back();
    ci.m_friction = btScalar(params.friction());
    ci.m_restitution = btScalar(params.restitution());
    ci.m_linearDamping = btScalar(params.linear_damping());
    ci.m_angularDamping = btScalar(params.angular_damping());
    auto body = std::make_unique<btRigidBody>(ci);
    body->setUserIndex(i / 2);
    body->setUserIndex2(i);
    body->setActivationState(DISABLE_DEACTIVATION);
    if (params.contact_stiffness() > 0) {
      // A compliant contact: Bullet turns the spring and damper into the contact's ERP and CFM.
      body->setContactStiffnessAndDamping(btScalar(params.contact_stiffness()), btScalar(params.contact_damping()));
    }
    w->world->addRigidBody(body.get());
    w->bodies.push_back(std::move(body));
  }

  // useReferenceFrameA: the hinge angle is the rotation of frame B against frame A about A's z.
  // Frames are chosen so that the angle at build time is the pose's angle.
  auto add_hinge = [&](int body_a, int body_b, const Eigen::Isometry3d& frame_a_world,
                       double angle_rad) {
    const btTransform fa = ToBt(frame_a_world);
    btTransform turn(btQuaternion(btVector3(0, 0, 1), btScalar(angle_rad)));
    const btTransform fb_world = fa * turn;
    const btTransform local_a = body_frames[body_a].inverse() * fa;
    const btTransform local_b = body_frames[body_b].inverse() * fb_world;
    auto hinge = std::make_unique<btHingeConstraint>(*w->bodies[body_a], *w->bodies[body_b], local_a,
                                                     local_b, /*useReferenceFrameA=*/true);
    hinge->setParam(BT_CONSTRAINT_ERP, btScalar(params.erp()), -1);
    w->world->addConstraint(hinge.get(), /*disableCollisionsBetweenLinkedBodies=*/true);
    w->hinges.push_back(std::move(hinge));
    return w->hinges.back().get();
  };
  const int n = robot.module_count();
  for (int m = 0; m < n; ++m) {
    Eigen::Isometry3d axis = pose.half(m, Half::kA);
    axis.pretranslate(lift);
    // z along the main diagonal through the module centre.
    const Eigen::Quaterniond to_diagonal =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), model::DiagonalAxis());
    axis.rotate(to_diagonal);
    auto* hinge = add_hinge(2 * m, 2 * m + 1, axis, model::DegToRad(robot.joints[m][0]));
    const btScalar limit = btScalar(model::DegToRad(model::kJointLimitDeg));
    hinge->setLimit(-limit, limit, kLimitSoftness, kLimitBias);
    w->joints.push_back({hinge, m, 0, m, 0, 0.0, false, 0.0, btTransform::getIdentity()});
  }
  for (const auto& c : robot.connections) {
    const int body_a = 2 * c.module_a + static_cast<int>(model::FaceHalf(c.face_a));
    const int body_b = 2 * c.module_b + static_cast<int>(model::FaceHalf(c.face_b));
    Eigen::Isometry3d face = pose.halves[body_a] * model::FaceFrame(c.face_a);
    face.pretranslate(lift);
    // Frame A at angle 0 and frame B at the connection's angle, so the measured angle is the
    // model's (wrapped); Recentre then turns frame A to it, leaving a measured angle of 0.
    const double angle = model::DegToRad(model::ConnectionAngleDeg(robot, c));
    auto* hinge = add_hinge(body_a, body_b, face, angle);
    Joint joint{hinge,  c.module_a, c.face_a, c.module_b, c.face_b, model::DegToRad(90.0 * c.orientation),
                true,   angle,      hinge->getFrameOffsetA()};
    w->Recentre(joint, angle);
    w->joints.push_back(joint);
  }
  w->max_impulse = params.servo_max_torque_ncm() * kNcmToKgCm2PerS2 * params.timestep_s();
  return std::unique_ptr<BulletHingeWorld>(new BulletHingeWorld(robot, std::move(w)));
}

void BulletHingeWorld::Step() {
  Impl& w = *impl_;
  const int n = robot().module_count();
  for (int i = 0; i < static_cast<int>(w.joints.size()); ++i) {
    Joint& j = w.joints[i];
    // A connection's hinge measures the change since the last recentring (see Recentre).
    const double angle = j.connection ? Impl::ConnectionAngleRad(j) : double(j.hinge->getHingeAngle());
    if (j.connection) w.Recentre(j, angle);
    const double target = j.connection ? model::DegToRad(ConnectionTargetDeg(i - n)) + j.orientation_rad
                                       : model::DegToRad(InternalTargetDeg(j.module_a));
    const double velocity = ServoVelocityRad(target - angle, w.params);
    j.hinge->enableAngularMotor(true, btScalar(velocity), btScalar(w.max_impulse));
  }
  const btScalar dt = btScalar(w.params.timestep_s());
  // maxSubSteps = 0: exactly one step of dt, no interpolation, no accumulated remainder.
  w.world->stepSimulation(dt, 0, dt);
  w.dispatcher->NextStep();
  w.peak_contact_impulse = bullet::PeakContactImpulse(*w.world->getDispatcher(), w.peak_contact_impulse);
}

Eigen::Vector3d BulletHingeWorld::CentreOfMass() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& b : impl_->bodies) sum += FromBt(b->getCenterOfMassPosition());
  return sum / static_cast<double>(impl_->bodies.size());
}

double BulletHingeWorld::TakePeakContactImpulse() {
  const double peak = impl_->peak_contact_impulse;
  impl_->peak_contact_impulse = 0;
  return peak;
}

std::string BulletHingeWorld::CheckHealth() const {
  const Impl& w = *impl_;
  for (size_t i = 0; i < w.bodies.size(); ++i) {
    const btRigidBody& b = *w.bodies[i];
    const btVector3 p = b.getCenterOfMassPosition();
    const btVector3 v = b.getLinearVelocity();
    const btVector3 av = b.getAngularVelocity();
    const btQuaternion q = b.getOrientation();
    const std::string reason = NonFiniteBody(
        int(i), {p.x(), p.y(), p.z(), v.x(), v.y(), v.z(), av.x(), av.y(), av.z(), q.x(), q.y(), q.z(), q.w()});
    if (!reason.empty()) return reason;
  }
  for (const Joint& j : w.joints) {
    const btRigidBody& a = j.hinge->getRigidBodyA();
    const btRigidBody& b = j.hinge->getRigidBodyB();
    const btVector3 pa = a.getCenterOfMassTransform() * j.hinge->getFrameOffsetA().getOrigin();
    const btVector3 pb = b.getCenterOfMassTransform() * j.hinge->getFrameOffsetB().getOrigin();
    const double gap = (pa - pb).length();
    if (!(gap <= w.params.joint_tolerance_cm())) {
      return j.connection ? absl::StrCat("joint between modules ", j.module_a, " and ", j.module_b,
                                    " pulled apart by ", gap, " cm")
                     : absl::StrCat("internal joint of module ", j.module_a, " pulled apart by ", gap, " cm");
    }
  }
  return "";
}

void BulletHingeWorld::AppendBodyPoses(v1::TrajectoryFrame* frame) const {
  for (size_t i = 0; i < impl_->bodies.size(); ++i) {
    // The half's frame (the module centre), not the body's centroid frame.
    bullet::AppendHalfPose(impl_->bodies[i]->getCenterOfMassTransform(), i % 2 == 0 ? Half::kA : Half::kB, frame);
  }
}

double BulletHingeWorld::MeasuredInternalAngleDeg(int module) const {
  return model::RadToDeg(impl_->joints[module].hinge->getHingeAngle());
}

double BulletHingeWorld::MeasuredConnectionAngleDeg(int connection) const {
  const Joint& j = impl_->joints[robot().module_count() + connection];
  return model::RadToDeg(Impl::ConnectionAngleRad(j) - j.orientation_rad);
}

namespace {

absl::StatusOr<std::unique_ptr<World>> BuildIt(const model::Robot& robot, const model::Pose& pose,
                                             const v1::SimulationParams& params, const BuildOptions& options) {
  return std::unique_ptr<World>(BulletHingeWorld::Build(robot, pose, params, options));
}

}  // namespace

WorldBuilder BulletHingeWorldBuilder() { return {v1::ENGINE_BULLET_HINGE, &BuildIt}; }

}  // namespace coevo::sim
