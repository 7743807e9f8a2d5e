#include "explore/sim/collision_world.hpp"

#include <btBulletCollisionCommon.h>

#include <cmath>

namespace explore::sim {
namespace {

// Walls and robot are extruded to this height (metres); the world is planar.
constexpr double kHalfHeight = 0.5;

btTransform ToBt(const Pose2& p) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(p.x, p.y, 0.0));
  t.setRotation(btQuaternion(btVector3(0, 0, 1), p.yaw));
  return t;
}

// Bullet rounds box corners by the collision margin; 1 mm keeps the shapes exact to 1 mm.
constexpr double kMargin = 0.001;

struct AnyContact : btCollisionWorld::ContactResultCallback {
  btScalar addSingleResult(btManifoldPoint& pt, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    if (pt.getDistance() < 0.0) touching = true;
    return 0;
  }
  bool touching = false;
};

}  // namespace

struct CollisionWorld::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btBoxShape>> wall_shapes;
  std::vector<std::unique_ptr<btCollisionObject>> walls;
  std::unique_ptr<btBoxShape> robot_shape;
  double half_length = 0.0, half_width = 0.0;
};

CollisionWorld::CollisionWorld(const std::vector<Box2>& walls, double robot_length_m,
                               double robot_width_m)
    : impl_(std::make_unique<Impl>()) {
  impl_->half_length = 0.5 * robot_length_m;
  impl_->half_width = 0.5 * robot_width_m;
  for (const Box2& b : walls) {
    auto shape = std::make_unique<btBoxShape>(
        btVector3(0.5 * (b.max_x - b.min_x), 0.5 * (b.max_y - b.min_y), kHalfHeight));
    shape->setMargin(kMargin);
    auto obj = std::make_unique<btCollisionObject>();
    btTransform t;
    t.setIdentity();
    t.setOrigin(btVector3(0.5 * (b.min_x + b.max_x), 0.5 * (b.min_y + b.max_y), 0.0));
    obj->setWorldTransform(t);
    obj->setCollisionShape(shape.get());
    impl_->world.addCollisionObject(obj.get(), btBroadphaseProxy::StaticFilter,
                                    btBroadphaseProxy::AllFilter);
    impl_->wall_shapes.push_back(std::move(shape));
    impl_->walls.push_back(std::move(obj));
  }
  impl_->robot_shape = std::make_unique<btBoxShape>(
      btVector3(impl_->half_length, impl_->half_width, 0.5 * kHalfHeight));
  impl_->robot_shape->setMargin(kMargin);
  impl_->world.updateAabbs();
}

CollisionWorld::~CollisionWorld() {
  for (auto& obj : impl_->walls) impl_->world.removeCollisionObject(obj.get());
}

SweepResult CollisionWorld::Sweep(const Pose2& from, const Pose2& to) const {
  SweepResult result;
  btCollisionWorld::ClosestConvexResultCallback cb(btVector3(0, 0, 0), btVector3(0, 0, 0));
  impl_->world.convexSweepTest(impl_->robot_shape.get(), ToBt(from), ToBt(to), cb);
  if (cb.hasHit()) {
    result.hit = true;
    result.fraction = cb.m_closestHitFraction;
    result.normal_x = cb.m_hitNormalWorld.x();
    result.normal_y = cb.m_hitNormalWorld.y();
    result.point_x = cb.m_hitPointWorld.x();
    result.point_y = cb.m_hitPointWorld.y();
  }
  return result;
}

bool CollisionWorld::Overlaps(const Pose2& pose, double margin_m) const {
  btBoxShape shape(btVector3(impl_->half_length + margin_m, impl_->half_width + margin_m,
                             0.5 * kHalfHeight));
  shape.setMargin(kMargin);
  btCollisionObject probe;
  probe.setCollisionShape(&shape);
  probe.setWorldTransform(ToBt(pose));
  AnyContact cb;
  impl_->world.contactTest(&probe, cb);
  return cb.touching;
}

}  // namespace explore::sim
