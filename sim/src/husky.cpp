// DART is used here alone.
#include "husky.hpp"

#include <dart/collision/ode/OdeCollisionDetector.hpp>
#include <dart/constraint/ConstraintSolver.hpp>
#include <dart/dynamics/BodyNode.hpp>
#include <dart/dynamics/BoxShape.hpp>
#include <dart/dynamics/FreeJoint.hpp>
#include <dart/dynamics/HeightmapShape.hpp>
#include <dart/dynamics/RevoluteJoint.hpp>
#include <dart/dynamics/Skeleton.hpp>
#include <dart/dynamics/SphereShape.hpp>
#include <dart/dynamics/WeldJoint.hpp>
#include <dart/simulation/World.hpp>
#include <ode/odeinit.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <streambuf>

namespace muons::sim {
namespace {

using namespace dart::dynamics;

// husky_description (noetic-devel), see FACTS.md.
constexpr double kChassis[3] = {0.9874, 0.5709, 0.2475};
constexpr double kChassisMass = 46.034;
constexpr double kWheelRadius = 0.1651, kWheelMass = 2.637;
constexpr double kWheelbase = 0.512, kTrack = 0.5708;
constexpr double kBaseHeight = 0.13228;  // base_link above the ground

// Debian's DART is built without NDEBUG and prints "Dbg" lines (e.g. the ODE heightfield's
// AABB) on std::cout; the sim prints only its own output, so DART calls run with std::cout
// sent nowhere. The sim writes with stdio, which this does not touch.
class QuietDart {
 public:
  QuietDart() : saved_(std::cout.rdbuf(&null_)) {}
  ~QuietDart() { std::cout.rdbuf(saved_); }
  QuietDart(const QuietDart&) = delete;
  QuietDart& operator=(const QuietDart&) = delete;

 private:
  struct NullBuffer : std::streambuf {
    int overflow(int c) override { return traits_type::not_eof(c); }
  };
  NullBuffer null_;
  std::streambuf* saved_;
};

}  // namespace

struct Husky::Impl {
  dart::simulation::WorldPtr world;
  SkeletonPtr robot;
  BodyNode* chassis = nullptr;
  RevoluteJoint* wheels[4] = {};  // front-left, front-right, rear-left, rear-right
  const Heightmap* terrain = nullptr;
  DriveCommand current;
};

Husky::Husky(const Heightmap& terrain, HuskyParams params) : impl_(std::make_unique<Impl>()), params_(params) {
  const QuietDart quiet;
  // ODE keeps collision data per thread; campaign workers each simulate their own Husky.
  static const int ode_library = dInitODE2(0);
  static thread_local const int ode_thread_data = dAllocateODEDataForThread(dAllocateMaskAll);
  (void)ode_library;
  (void)ode_thread_data;
  Impl& m = *impl_;
  m.terrain = &terrain;
  m.world = dart::simulation::World::create("muons");
  m.world->setTimeStep(params.time_step);
  m.world->setGravity(Eigen::Vector3d(0, 0, -9.81));
  m.world->getConstraintSolver()->setCollisionDetector(dart::collision::OdeCollisionDetector::create());

  // Terrain: DART's heightfield runs width along +x and depth along -y from its centre, so
  // rows are flipped and the shape is centred on the map.
  SkeletonPtr ground = Skeleton::create("terrain");
  BodyNode* gb = ground->createJointAndBodyNodePair<WeldJoint>().second;
  auto field = std::make_shared<HeightmapShape<float>>();
  std::vector<float> rows(terrain.z.size());
  for (int j = 0; j < terrain.ny; ++j)
    std::copy_n(terrain.z.begin() + static_cast<std::size_t>(terrain.ny - 1 - j) * terrain.nx, terrain.nx,
                rows.begin() + static_cast<std::size_t>(j) * terrain.nx);
  field->setHeightField(terrain.nx, terrain.ny, rows);
  field->setScale(Eigen::Vector3f(static_cast<float>(terrain.resolution), static_cast<float>(terrain.resolution), 1.0f));
  auto* gs = gb->createShapeNodeWith<CollisionAspect, DynamicsAspect>(field);
  gs->getDynamicsAspect()->setFrictionCoeff(params.friction);
  Eigen::Isometry3d centre = Eigen::Isometry3d::Identity();
  centre.translation() = Eigen::Vector3d(terrain.x0 + terrain.width() / 2, terrain.y0 + terrain.depth() / 2, 0);
  static_cast<WeldJoint*>(gb->getParentJoint())->setTransformFromParentBodyNode(centre);
  m.world->addSkeleton(ground);

  // The Husky: base_link with the chassis box and its inertia, four spherical tyres.
  m.robot = Skeleton::create("husky");
  BodyNode::Properties body;
  body.mName = "base_link";
  body.mInertia.setMass(kChassisMass);
  // Centred laterally: the A200 is symmetric, and the URDF's -0.085 m lateral COM offset made it
  // drift when turning on the spot.
  body.mInertia.setLocalCOM(Eigen::Vector3d(-0.00065, 0.0, 0.062));
  body.mInertia.setMoment(0.6022, 1.7386, 2.0296, -0.02364, -0.1197, -0.001544);
  m.chassis = m.robot->createJointAndBodyNodePair<FreeJoint>(nullptr, FreeJoint::Properties(), body).second;
  auto* box = m.chassis->createShapeNodeWith<CollisionAspect, DynamicsAspect>(
      std::make_shared<BoxShape>(Eigen::Vector3d(kChassis[0], kChassis[1], kChassis[2])));
  Eigen::Isometry3d box_at = Eigen::Isometry3d::Identity();
  box_at.translation() = Eigen::Vector3d(0, 0, kChassis[2] / 2 + 0.03);  // the body sits above the axles
  box->setRelativeTransform(box_at);
  box->getDynamicsAspect()->setFrictionCoeff(0.5);
  const double axle_z = kWheelRadius - kBaseHeight;
  int w = 0;
  for (double x : {kWheelbase / 2, -kWheelbase / 2})
    for (double y : {kTrack / 2, -kTrack / 2}) {
      RevoluteJoint::Properties jp;
      jp.mName = "wheel" + std::to_string(w);
      jp.mAxis = Eigen::Vector3d::UnitY();
      jp.mT_ParentBodyToJoint.translation() = Eigen::Vector3d(x, y, axle_z);
      BodyNode::Properties wb;
      wb.mName = "tyre" + std::to_string(w);
      wb.mInertia.setMass(kWheelMass);
      wb.mInertia.setMoment(0.02467, 0.04411, 0.02467, 0, 0, 0);
      auto pair = m.robot->createJointAndBodyNodePair<RevoluteJoint>(m.chassis, jp, wb);
      auto* tyre = pair.second->createShapeNodeWith<CollisionAspect, DynamicsAspect>(std::make_shared<SphereShape>(kWheelRadius));
      tyre->getDynamicsAspect()->setFrictionCoeff(params.friction);
      RevoluteJoint* j = pair.first;
      j->setActuatorType(Joint::SERVO);
      j->setForceLowerLimit(0, -params.wheel_torque_limit);
      j->setForceUpperLimit(0, params.wheel_torque_limit);
      j->setVelocityLowerLimit(0, -20);
      j->setVelocityUpperLimit(0, 20);
      m.wheels[w++] = j;
    }
  m.world->addSkeleton(m.robot);
}

Husky::~Husky() = default;

void Husky::place(double x, double y, double yaw) {
  Impl& m = *impl_;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // Highest ground under the footprint, so no tyre starts inside the terrain.
  double ground = -1e9;
  for (double dx : {-0.5, 0.0, 0.5})
    for (double dy : {-0.35, 0.0, 0.35})
      ground = std::max(ground, m.terrain->height(x + dx * std::cos(yaw) - dy * std::sin(yaw),
                                                   y + dx * std::sin(yaw) + dy * std::cos(yaw)));
  T.translation() = Eigen::Vector3d(x, y, ground + kBaseHeight + 0.02);
  m.robot->getJoint(0)->setPositions(FreeJoint::convertToPositions(T));
  m.robot->resetVelocities();
  m.current = {};
  for (int i = 0; i < static_cast<int>(1.0 / params_.time_step); ++i) step({});  // settle for a second
}

void Husky::step(const DriveCommand& command) {
  const QuietDart quiet;
  Impl& m = *impl_;
  const double dt = params_.time_step;
  const auto toward = [dt](double from, double to, double rate, double limit) {
    to = std::clamp(to, -limit, limit);
    return from + std::clamp(to - from, -rate * dt, rate * dt);
  };
  m.current.v = toward(m.current.v, command.v, params_.max_accel, params_.max_speed);
  m.current.omega = toward(m.current.omega, command.omega, params_.max_alpha, params_.max_omega);
  const double half = kTrack * params_.separation_multiplier / 2;
  const double left = (m.current.v - m.current.omega * half) / kWheelRadius;
  const double right = (m.current.v + m.current.omega * half) / kWheelRadius;
  // World::step() clears commands, so they are set every step. Wheels 0 and 2 are on the left.
  m.wheels[0]->setCommand(0, left);
  m.wheels[2]->setCommand(0, left);
  m.wheels[1]->setCommand(0, right);
  m.wheels[3]->setCommand(0, right);
  m.world->step();
}

HuskyState Husky::state() const {
  const Impl& m = *impl_;
  const Eigen::Isometry3d T = m.chassis->getWorldTransform();
  const Eigen::Matrix3d R = T.linear();
  HuskyState s;
  s.x = T.translation().x();
  s.y = T.translation().y();
  s.z = T.translation().z();
  s.yaw = std::atan2(R(1, 0), R(0, 0));
  s.pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  s.roll = std::atan2(R(2, 1), R(2, 2));
  s.up_z = R(2, 2);
  const Eigen::Vector3d v = m.chassis->getLinearVelocity();
  s.speed = std::hypot(v.x(), v.y());
  s.time = m.world->getTime();
  return s;
}

}  // namespace muons::sim
