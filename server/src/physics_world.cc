#include "sail/server/physics_world.h"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>

#include "sail/common/check.h"

namespace sail::server {

struct PhysicsWorld::Impl {
  PhysicsConfig config;
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btDeformableBodySolver> deformable_solver;  // deformable worlds only
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  btDeformableMultiBodyDynamicsWorld* deformable_world = nullptr;  // world, when deformable
  long long steps = 0;
};

PhysicsWorld::PhysicsWorld(const PhysicsConfig& config) : impl_(std::make_unique<Impl>()) {
  SAIL_THROW_UNLESS(config.dt_s > 0 && config.dt_s <= 0.01,
                    "physics step dt_s must be in (0, 0.01] s, got " << config.dt_s);
  SAIL_THROW_UNLESS(config.solver_iterations > 0,
                    "solver_iterations must be positive, got " << config.solver_iterations);
  SAIL_THROW_UNLESS(config.gravity_m_s2.allFinite(), "gravity must be finite");
  Impl& m = *impl_;
  m.config = config;
  const Eigen::Vector3d& g = config.gravity_m_s2;
  if (config.deformable) {
    // Soft-rigid collision algorithms, and the deformable solver that
    // integrates cloth implicitly (backward Euler, conjugate gradients) and
    // solves its contacts with the rigid and multibody ones.
    m.collision_config = std::make_unique<btSoftBodyRigidBodyCollisionConfiguration>();
    m.dispatcher = std::make_unique<btCollisionDispatcher>(m.collision_config.get());
    m.broadphase = std::make_unique<btDbvtBroadphase>();
    m.deformable_solver = std::make_unique<btDeformableBodySolver>();
    auto solver = std::make_unique<btDeformableMultiBodyConstraintSolver>();
    solver->setDeformableSolver(m.deformable_solver.get());
    auto world = std::make_unique<btDeformableMultiBodyDynamicsWorld>(
        m.dispatcher.get(), m.broadphase.get(), solver.get(), m.collision_config.get(),
        m.deformable_solver.get());
    m.deformable_world = world.get();
    m.solver = std::move(solver);
    m.world = std::move(world);
    btSoftBodyWorldInfo& info = m.deformable_world->getWorldInfo();
    info.m_gravity = btVector3(g.x(), g.y(), g.z());
    // Soft bodies meet rigid shapes through a sparse signed-distance field
    // sampled on voxel corners and interpolated within each voxel. Bullet's
    // usual 25 cm voxels blur a box's field near its edges: a soft object on
    // a 14 cm pedestal sank 3-9 cm into it. At 5 mm it rests within the
    // 2 mm margin (SoftObject.ABreastRestsOnASmallPedestalsTopNotInIt). The
    // field is built lazily per shape and cell of 3^3 voxels, so the finer
    // grid costs where soft nodes go, once; Bullet empties the whole cache
    // past 256 k cells and builds again.
    info.m_sparsesdf.setDefaultVoxelsz(0.005);
    info.m_sparsesdf.Reset();
  } else {
    m.collision_config = std::make_unique<btDefaultCollisionConfiguration>();
    m.dispatcher = std::make_unique<btCollisionDispatcher>(m.collision_config.get());
    m.broadphase = std::make_unique<btDbvtBroadphase>();
    m.solver = std::make_unique<btMultiBodyConstraintSolver>();
    m.world = std::make_unique<btMultiBodyDynamicsWorld>(m.dispatcher.get(), m.broadphase.get(),
                                                         m.solver.get(), m.collision_config.get());
  }
  m.world->setGravity(btVector3(g.x(), g.y(), g.z()));
  btContactSolverInfo& info = m.world->getSolverInfo();
  info.m_numIterations = config.solver_iterations;
  // Stop iterating once the solver has converged (resting contacts converge
  // in a few iterations); the test is deterministic, so runs stay repeatable.
  info.m_leastSquaresResidualThreshold = 1e-8;
  // Reproducible runs: no randomised constraint order, deterministic pair order.
  info.m_solverMode &= ~SOLVER_RANDMIZE_ORDER;
  info.m_solverMode |= SOLVER_USE_WARMSTARTING;
  m.world->getDispatchInfo().m_deterministicOverlappingPairs = true;
}

PhysicsWorld::~PhysicsWorld() = default;

void PhysicsWorld::Step() {
  // One fixed substep of exactly dt_s, no interpolation.
  impl_->world->stepSimulation(impl_->config.dt_s, 1, impl_->config.dt_s);
  ++impl_->steps;
}

double PhysicsWorld::time_s() const {
  return static_cast<double>(impl_->steps) * impl_->config.dt_s;
}
long long PhysicsWorld::steps() const { return impl_->steps; }
const PhysicsConfig& PhysicsWorld::config() const { return impl_->config; }
btMultiBodyDynamicsWorld* PhysicsWorld::world() { return impl_->world.get(); }
btDeformableMultiBodyDynamicsWorld* PhysicsWorld::deformable_world() {
  return impl_->deformable_world;
}

}  // namespace sail::server
