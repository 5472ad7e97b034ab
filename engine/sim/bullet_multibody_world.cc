#include "sim/bullet_multibody_world.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <BulletDynamics/Featherstone/btMultiBodyPoint2Point.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <vector>

#include "absl/strings/str_cat.h"
#include "model/geometry.h"
#include "sim/bullet_common.h"
#include "sim/bullet_neighbour_filter.h"
#include "sim/joint_tree.h"
#include "sim/world.h"

namespace coevo::sim {
namespace {

using model::Half;

constexpr double kNcmToKgCm2PerS2 = 100.0;  // 1 N*cm = 100 kg*cm^2/s^2

using bullet::FromBt;
using bullet::ToBt;
btQuaternion ToBt(const Eigen::Quaterniond& q) {
  return btQuaternion(btScalar(q.x()), btScalar(q.y()), btScalar(q.z()), btScalar(q.w()));
}
Eigen::Matrix3d FromBt(const btMatrix3x3& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = m[i][k];
  }
  return r;
}

}  // namespace

// Members in creation order: destruction runs in reverse, as Bullet requires.
struct BulletMultibodyWorld::Impl {
  v1::SimulationParams params;
  Layout layout;
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<NeighbourFilter> filter;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  bullet::Ground ground;
  std::unique_ptr<btConvexHullShape> half_shape[2];
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;  // per half
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<int> link;                      // per half: its link, -1 for the base
  std::vector<btMultiBodyJointMotor*> motor;  // per joint: null for a loop
  std::vector<Eigen::Vector3d> centroid;      // per half: the centroid in the half's frame
  std::vector<LoopHold> loops;  // per joint (loops only), in the halves' centroid frames
  double max_impulse = 0;
  double peak_contact_impulse = 0;

  ~Impl() {
    if (!world) return;
    for (auto& c : constraints) world->removeMultiBodyConstraint(c.get());
    if (body) world->removeMultiBody(body.get());
    for (auto& c : colliders) world->removeCollisionObject(c.get());
    if (ground.body) world->removeRigidBody(ground.body.get());
  }

  btTransform CentroidFrame(int half) const { return colliders[half]->getWorldTransform(); }

  double AngleRad(int joint) const {
    const JointSpec& j = layout.joints[joint];
    if (j.tree) return model::DegToRad(j.initial_deg) + double(body->getJointPos(link[j.child]));
    // A loop: its twist since build about its axis (unactuated, so no unwrapping is needed).
    return model::DegToRad(j.initial_deg) + LoopTwistRad(loops[joint], FromBt(CentroidFrame(j.half_a).getBasis()),
                                                         FromBt(CentroidFrame(j.half_b).getBasis()));
  }
};

BulletMultibodyWorld::BulletMultibodyWorld(const model::Robot& robot, std::unique_ptr<Impl> impl)
    : World(robot), impl_(std::move(impl)) {}
BulletMultibodyWorld::~BulletMultibodyWorld() = default;

std::unique_ptr<BulletMultibodyWorld> BulletMultibodyWorld::Build(const model::Robot& robot, const model::Pose& pose,
                                                                  const v1::SimulationParams& params) {
  auto w = std::make_unique<Impl>();
  w->params = params;
  const double margin = params.collision_margin_cm();
  w->layout = MakeLayout(robot, pose, margin + params.drop_height_cm());
  const Layout& l = w->layout;
  const int halves = 2 * robot.module_count();

  w->configuration = std::make_unique<btDefaultCollisionConfiguration>();
  w->dispatcher = std::make_unique<btCollisionDispatcher>(w->configuration.get());
  w->broadphase = std::make_unique<btDbvtBroadphase>();
  w->filter = std::make_unique<NeighbourFilter>(robot, params.self_collision());
  w->broadphase->getOverlappingPairCache()->setOverlapFilterCallback(w->filter.get());
  w->solver = std::make_unique<btMultiBodyConstraintSolver>();
  w->world = std::make_unique<btMultiBodyDynamicsWorld>(w->dispatcher.get(), w->broadphase.get(), w->solver.get(),
                                                        w->configuration.get());
  bullet::ConfigureWorld(*w->world, params);
  bullet::AddGround(*w->world, params, &w->ground);
  bullet::MakeHalfHulls(margin, w->half_shape);
  const double half_mass = params.module_mass_kg() / 2;
  btVector3 inertia[2];
  for (int h = 0; h < 2; ++h) w->half_shape[h]->calculateLocalInertia(btScalar(half_mass), inertia[h]);

  // The centroid frame of every half, and the links in breadth-first order (a parent's link
  // index below its children's, as btMultiBody requires).
  std::vector<Eigen::Isometry3d> com(halves);
  for (int h = 0; h < halves; ++h) {
    w->centroid.push_back(model::HalfCentroid(h % 2 == 0 ? Half::kA : Half::kB));
    com[h] = l.frames[h] * Eigen::Translation3d(w->centroid[h]);
  }
  std::vector<int> order;
  for (std::deque<int> queue = {0}; !queue.empty(); queue.pop_front()) {
    order.push_back(queue.front());
    for (int c : l.children[queue.front()]) queue.push_back(c);
  }
  w->link.assign(halves, -1);
  for (int i = 1; i < static_cast<int>(order.size()); ++i) w->link[order[i]] = i - 1;

  w->body = std::make_unique<btMultiBody>(halves - 1, btScalar(half_mass), inertia[0], false, false);
  w->body->setBaseWorldTransform(ToBt(com[0]));
  for (int i = 1; i < static_cast<int>(order.size()); ++i) {
    const int c = order[i], p = l.parent[c];
    const JointSpec& j = l.joints[l.joint_of[c]];
    const Eigen::Matrix3d rc = com[c].linear(), rp = com[p].linear();
    const Eigen::Vector3d axis = rc.transpose() * (c == j.half_b ? j.axis : Eigen::Vector3d(-j.axis));
    w->body->setupRevolute(w->link[c], btScalar(half_mass), inertia[c % 2], w->link[p],
                           ToBt(Eigen::Quaterniond(rc.transpose() * rp)), ToBt(axis),
                           ToBt(Eigen::Vector3d(rp.transpose() * (j.anchor - com[p].translation()))),
                           ToBt(Eigen::Vector3d(rc.transpose() * (com[c].translation() - j.anchor))), true);
  }
  w->body->finalizeMultiDof();
  w->body->setLinearDamping(btScalar(params.linear_damping()));
  w->body->setAngularDamping(btScalar(params.angular_damping()));
  w->body->setHasSelfCollision(params.self_collision());
  w->world->addMultiBody(w->body.get());

  for (int h = 0; h < halves; ++h) {
    auto collider = std::make_unique<btMultiBodyLinkCollider>(w->body.get(), w->link[h]);
    collider->setCollisionShape(w->half_shape[h % 2].get());
    collider->setWorldTransform(ToBt(com[h]));
    collider->setFriction(btScalar(params.friction()));
    collider->setRestitution(btScalar(params.restitution()));
    collider->setUserIndex(h / 2);
    collider->setUserIndex2(h);
    if (params.contact_stiffness() > 0) {
      collider->setContactStiffnessAndDamping(btScalar(params.contact_stiffness()), btScalar(params.contact_damping()));
    }
    w->world->addCollisionObject(collider.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
    if (w->link[h] < 0) {
      w->body->setBaseCollider(collider.get());
    } else {
      w->body->getLink(w->link[h]).m_collider = collider.get();
    }
    w->colliders.push_back(std::move(collider));
  }

  w->max_impulse = params.servo_max_torque_ncm() * kNcmToKgCm2PerS2 * params.timestep_s();
  w->motor.assign(l.joints.size(), nullptr);
  w->loops.resize(l.joints.size());
  for (int i = 0; i < static_cast<int>(l.joints.size()); ++i) {
    const JointSpec& j = l.joints[i];
    if (j.tree) {
      const int link = w->link[j.child];
      auto motor = std::make_unique<btMultiBodyJointMotor>(w->body.get(), link, 0, btScalar(0),
                                                           btScalar(w->max_impulse));
      w->motor[i] = motor.get();
      w->world->addMultiBodyConstraint(motor.get());
      w->constraints.push_back(std::move(motor));
      auto limit = std::make_unique<btMultiBodyJointLimitConstraint>(
          w->body.get(), link, btScalar(model::DegToRad(j.low_deg - j.initial_deg)),
          btScalar(model::DegToRad(j.high_deg - j.initial_deg)));
      w->world->addMultiBodyConstraint(limit.get());
      w->constraints.push_back(std::move(limit));
      continue;
    }
    const LoopHold& loop = w->loops[i] = MakeLoopHold(j, com[j.half_a], com[j.half_b]);
    for (int k = 0; k < 2; ++k) {
      auto p2p = std::make_unique<btMultiBodyPoint2Point>(w->body.get(), w->link[j.half_a], w->body.get(),
                                                          w->link[j.half_b], ToBt(loop.points_a[k]),
                                                          ToBt(loop.points_b[k]));
      w->world->addMultiBodyConstraint(p2p.get());
      w->constraints.push_back(std::move(p2p));
    }
  }
  return std::unique_ptr<BulletMultibodyWorld>(new BulletMultibodyWorld(robot, std::move(w)));
}

void BulletMultibodyWorld::Step() {
  Impl& w = *impl_;
  for (int i = 0; i < static_cast<int>(w.layout.joints.size()); ++i) {
    if (w.motor[i] == nullptr) continue;  // a loop: held, not driven
    const JointSpec& j = w.layout.joints[i];
    const double target = model::DegToRad(j.internal ? InternalTargetDeg(j.index) : ConnectionTargetDeg(j.index));
    w.motor[i]->setVelocityTarget(btScalar(ServoVelocityRad(target - w.AngleRad(i), w.params)));
  }
  const btScalar dt = btScalar(w.params.timestep_s());
  w.world->stepSimulation(dt, 0, dt);
  w.peak_contact_impulse = bullet::PeakContactImpulse(*w.world->getDispatcher(), w.peak_contact_impulse);
}

Eigen::Vector3d BulletMultibodyWorld::CentreOfMass() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& c : impl_->colliders) sum += FromBt(c->getWorldTransform().getOrigin());
  return sum / static_cast<double>(impl_->colliders.size());
}

double BulletMultibodyWorld::TakePeakContactImpulse() {
  const double peak = impl_->peak_contact_impulse;
  impl_->peak_contact_impulse = 0;
  return peak;
}

std::string BulletMultibodyWorld::CheckHealth() const {
  const Impl& w = *impl_;
  for (int h = 0; h < static_cast<int>(w.colliders.size()); ++h) {
    const btTransform t = w.CentroidFrame(h);
    const btQuaternion q = t.getRotation();
    const btVector3 o = t.getOrigin();
    const double velocity = w.link[h] < 0 ? double(w.body->getBaseVel().length()) : double(w.body->getJointVel(w.link[h]));
    const std::string reason = NonFiniteBody(h, {o.x(), o.y(), o.z(), q.x(), q.y(), q.z(), q.w(), velocity});
    if (!reason.empty()) return reason;
  }
  for (int i = 0; i < static_cast<int>(w.layout.joints.size()); ++i) {
    const JointSpec& j = w.layout.joints[i];
    if (j.tree) continue;
    for (int k = 0; k < 2; ++k) {
      const btVector3 pa = w.CentroidFrame(j.half_a) * ToBt(w.loops[i].points_a[k]);
      const btVector3 pb = w.CentroidFrame(j.half_b) * ToBt(w.loops[i].points_b[k]);
      const double gap = (pa - pb).length();
      if (!(gap <= w.params.joint_tolerance_cm())) {
        const model::Connection& c = robot().connections[j.index];
        return absl::StrCat("joint between modules ", c.module_a, " and ", c.module_b, " pulled apart by ", gap,
                            " cm");
      }
    }
  }
  return "";
}

void BulletMultibodyWorld::AppendBodyPoses(v1::TrajectoryFrame* frame) const {
  for (int h = 0; h < static_cast<int>(impl_->colliders.size()); ++h) {
    // The half's frame (the module centre), not the centroid frame.
    bullet::AppendHalfPose(impl_->CentroidFrame(h), h % 2 == 0 ? Half::kA : Half::kB, frame);
  }
}

double BulletMultibodyWorld::MeasuredInternalAngleDeg(int module) const {
  return model::RadToDeg(impl_->AngleRad(module));
}

double BulletMultibodyWorld::MeasuredConnectionAngleDeg(int connection) const {
  return model::RadToDeg(impl_->AngleRad(robot().module_count() + connection));
}

namespace {

absl::StatusOr<std::unique_ptr<World>> BuildIt(const model::Robot& robot, const model::Pose& pose,
                                             const v1::SimulationParams& params, const BuildOptions&) {
  return std::unique_ptr<World>(BulletMultibodyWorld::Build(robot, pose, params));
}

}  // namespace

WorldBuilder BulletMultibodyWorldBuilder() { return {v1::ENGINE_BULLET_MULTIBODY, &BuildIt}; }

}  // namespace coevo::sim
