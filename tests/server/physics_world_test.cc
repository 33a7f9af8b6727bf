#include "sail/server/physics_world.h"

#include <gtest/gtest.h>

#include "sail/common/check.h"

namespace sail::server {
namespace {

TEST(PhysicsWorld, CountsFixedSteps) {
  PhysicsWorld world(PhysicsConfig{0.002, 10, {0, 0, -kStandardGravity_m_s2}});
  for (int i = 0; i < 5; ++i) world.Step();
  EXPECT_EQ(world.steps(), 5);
  EXPECT_DOUBLE_EQ(world.time_s(), 0.01);
}

TEST(PhysicsWorld, RejectsBadConfig) {
  EXPECT_THROW(PhysicsWorld(PhysicsConfig{0.0, 10, {0, 0, -kStandardGravity_m_s2}}), Error);
  EXPECT_THROW(PhysicsWorld(PhysicsConfig{0.001, 0, {0, 0, -kStandardGravity_m_s2}}), Error);
}

}  // namespace
}  // namespace sail::server
