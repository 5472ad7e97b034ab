// The collision rule of both Bullet worlds, as a broadphase filter: bodies (or multibody links)
// carry their module id as user index (the ground carries -1).
#pragma once

#include <btBulletCollisionCommon.h>

#include <vector>

#include "model/robot.h"

namespace coevo::sim {

// Bodies carry their module id as user index (the ground carries -1). Halves of one module and
// halves of neighbouring modules never collide with each other; everything else does, unless
// self-collision is off, in which case only the ground does.
class NeighbourFilter : public btOverlapFilterCallback {
 public:
  NeighbourFilter(const model::Robot& robot, bool self_collision)
      : n_(robot.module_count()), self_collision_(self_collision), blocked_(n_ * n_, 0) {
    for (int m = 0; m < n_; ++m) blocked_[m * n_ + m] = 1;
    for (const auto& c : robot.connections) {
      blocked_[c.module_a * n_ + c.module_b] = 1;
      blocked_[c.module_b * n_ + c.module_a] = 1;
    }
  }
  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override {
    const int a = static_cast<btCollisionObject*>(p0->m_clientObject)->getUserIndex();
    const int b = static_cast<btCollisionObject*>(p1->m_clientObject)->getUserIndex();
    if (a < 0 || b < 0) return true;
    return self_collision_ && !blocked_[a * n_ + b];
  }

 private:
  int n_;
  bool self_collision_;
  std::vector<char> blocked_;
};

}  // namespace coevo::sim
