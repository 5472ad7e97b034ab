// What both Bullet worlds (the hinge world and the btMultiBody world) build alike: conversions, the
// halves' hulls, the contact solver's settings, the ground and the peak contact impulse of a step.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <memory>

#include <Eigen/Geometry>

#include "coevo/v1/sim.pb.h"
#include "model/geometry.h"

namespace coevo::sim::bullet {

inline btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
inline Eigen::Vector3d FromBt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
inline btTransform ToBt(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  return btTransform(btQuaternion(btScalar(q.x()), btScalar(q.y()), btScalar(q.z()), btScalar(q.w())),
                     ToBt(t.translation()));
}

// Each half as its convex polyhedron, shrunk by the collision margin that Bullet adds back around
// it, in a body frame at the half's centroid (index 0: half A). Returns the shrunk polyhedron's
// radius about its centroid (the halves are mirror images).
inline double MakeHalfHulls(double margin, std::unique_ptr<btConvexHullShape> (&shapes)[2]) {
  const double shrink = 1.0 - margin / model::kHalfExtentCm;
  double radius = 0;
  for (model::Half h : {model::Half::kA, model::Half::kB}) {
    auto shape = std::make_unique<btConvexHullShape>();
    for (const auto& v : model::HalfVertices(h)) {
      const Eigen::Vector3d p = v * shrink - model::HalfCentroid(h);
      shape->addPoint(ToBt(p), false);
      radius = std::max(radius, p.norm());
    }
    shape->recalcLocalAabb();
    shape->setMargin(btScalar(margin));
    shapes[static_cast<int>(h)] = std::move(shape);
  }
  return radius;
}

// Gravity and the contact solver. Joints carry their own ERP; the solver-wide ERPs are the
// contacts'. Bullet corrects a penetration shallower than the split depth by adding velocity at
// m_erp (which can push a robot along), and a deeper one by a position-only pass at m_erp2, which
// adds no velocity.
inline void ConfigureWorld(btDiscreteDynamicsWorld& world, const v1::SimulationParams& params) {
  world.setGravity(btVector3(0, 0, btScalar(-params.gravity_cm_s2())));
  auto& info = world.getSolverInfo();
  info.m_numIterations = static_cast<int>(params.solver_iterations());
  info.m_erp = btScalar(params.contact_erp());
  info.m_erp2 = 0.8f;
  info.m_splitImpulse = 1;
  info.m_splitImpulsePenetrationThreshold = btScalar(-params.split_impulse_depth_cm());
}

// The ground: a static plane z = 0, user index -1 (sim/bullet_neighbour_filter.h), added to `world`.
struct Ground {
  std::unique_ptr<btCollisionShape> shape;
  std::unique_ptr<btRigidBody> body;
};
inline void AddGround(btDiscreteDynamicsWorld& world, const v1::SimulationParams& params, Ground* ground) {
  ground->shape = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0);
  ground->body = std::make_unique<btRigidBody>(0, nullptr, ground->shape.get());
  ground->body->setUserIndex(-1);
  ground->body->setFriction(btScalar(params.friction()));
  ground->body->setRestitution(btScalar(params.restitution()));
  world.addRigidBody(ground->body.get());
}

// The largest contact impulse of the step just taken, or `peak` if that is larger.
inline double PeakContactImpulse(btDispatcher& dispatcher, double peak) {
  for (int i = 0, count = dispatcher.getNumManifolds(); i < count; ++i) {
    const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(i);
    for (int p = 0; p < manifold->getNumContacts(); ++p) {
      peak = std::max(peak, double(manifold->getContactPoint(p).getAppliedImpulse()));
    }
  }
  return peak;
}

// Appends the pose of a half's frame (the module centre) given its body's centroid frame.
inline void AppendHalfPose(const btTransform& centroid_frame, model::Half half, v1::TrajectoryFrame* frame) {
  const btVector3 origin = centroid_frame * ToBt(Eigen::Vector3d(-model::HalfCentroid(half)));
  const btQuaternion q = centroid_frame.getRotation();
  auto* pose = frame->add_bodies();
  for (double x : {origin.x(), origin.y(), origin.z()}) pose->add_position_cm(x);
  for (double x : {q.x(), q.y(), q.z(), q.w()}) pose->add_rotation(x);
}

}  // namespace coevo::sim::bullet
