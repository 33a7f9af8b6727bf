// The task scripts. Each reads like the instructions a person would
// give a teleoperator; the geometry (grasp heights, clearances) follows the
// shapes in the task's world file.
#include <cmath>
#include <functional>
#include <memory>

#include "operator_script.h"
#include "sail/common/check.h"
#include "sail/common/strings.h"

namespace sail::worlds {
namespace {

using detail::Above;
using detail::ArmScript;
using detail::Pace;
using detail::Rng;
using detail::ScriptedDemonstrator;
using Pose = Eigen::Isometry3d;
using Obs = DemoObservation;

double Yaw(const Pose& p) { return std::atan2(p.linear()(1, 0), p.linear()(0, 0)); }

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

// Of yaw + k * symmetry, the one closest to `reference` (a parallel gripper
// is symmetric under pi, a square under pi/2).
double NearestYaw(double yaw, double symmetry, double reference) {
  const double k = std::round(Wrap(reference - yaw) / symmetry);
  return Wrap(yaw + k * symmetry);
}

Eigen::Vector3d Up(double z) { return Eigen::Vector3d(0, 0, z); }

// tcp^-1 * object, measured once the grasp has settled; placements put the
// object where wanted by commanding desired * grasp^-1.
struct Grasp {
  Pose tcp_to_object = Pose::Identity();
};

// Measures the grasp of `object` by `arm` into `grasp`.
void MeasureGrasp(ArmScript* s, int arm, const std::string& object,
                  const std::shared_ptr<Grasp>& grasp) {
  s->Do([=](const Obs& o) {
    grasp->tcp_to_object = o.arms[static_cast<size_t>(arm)].tcp_pose.inverse() * o.Object(object);
  });
}

// The tool pose that puts the grasped object at `object_pose`.
Pose ToolFor(const Pose& object_pose, const Grasp& g) {
  return object_pose * g.tcp_to_object.inverse();
}

// Top-down pick: over the object, down to `grasp(o)`, close, lift to lift_z_m.
void Pick(ArmScript* s, int arm, const std::string& object, ArmScript::PoseFn grasp_pose,
          double close_width_m, double force_n, double lift_z_m,
          const std::shared_ptr<Grasp>& grasp, double hover_m = 0.06) {
  s->Move(
      [=](const Obs& o) {
        Pose p = grasp_pose(o);
        p.translation().z() = std::max(p.translation().z() + hover_m + 0.06, lift_z_m);
        return p;
      },
      Pace::kTransport);
  s->MaybePause();
  s->Approach(grasp_pose, hover_m);
  s->Settle(0.004, 1.5);
  s->Grip(close_width_m, force_n);
  s->Move(
      [=](const Obs& o) {
        Pose p = o.arms[static_cast<size_t>(arm)].tcp_pose;
        p.linear() = grasp_pose(o).linear();
        p.translation().z() += 0.02;
        return p;
      },
      Pace::kFine);
  s->Settle(0.004, 1.0);
  MeasureGrasp(s, arm, object, grasp);
  s->Move(
      [=](const Obs& o) {
        Pose p = ToolFor(o.Object(object), *grasp);
        p.linear() = grasp_pose(o).linear();
        p.translation().z() = lift_z_m;
        return p;
      },
      Pace::kApproach);
}

// Carries the grasped object over `target(o)` (an object pose), lowers it
// there, opens to open_width_m and backs off upwards.
void Place(ArmScript* s, int arm, const std::string& object, ArmScript::PoseFn target,
           double carry_z_m, double open_width_m, const std::shared_ptr<Grasp>& grasp,
           double hover_m = 0.05) {
  auto tool = [=](const Obs& o) { return ToolFor(target(o), *grasp); };
  s->Move(
      [=](const Obs& o) {
        Pose p = tool(o);
        p.translation().z() = std::max(p.translation().z() + hover_m + 0.04, carry_z_m);
        return p;
      },
      Pace::kTransport);
  s->MaybePause();
  s->Approach(tool, hover_m);
  s->Settle(0.003, 1.5);
  // Look again and correct for the object having moved in the fingers.
  MeasureGrasp(s, arm, object, grasp);
  s->Move(tool, Pace::kFine);
  s->Settle(0.003, 1.0);
  s->Grip(open_width_m, 20.0);
  s->Move(Above(tool, 0.1), Pace::kApproach);
  s->MaybePause();
}

// An object's pose with its translation replaced.
Pose At(const Pose& like, const Eigen::Vector3d& position) {
  Pose p = like;
  p.translation() = position;
  return p;
}

// A level object pose: yaw only, at `position`.
Pose Level(double yaw, const Eigen::Vector3d& position) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = position;
  return p;
}

// ------------------------------------------------------------ Franka tasks

void Lift(const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const double home = Yaw(first.arms[0].tcp_pose);
  auto grasp = std::make_shared<Grasp>();
  Pick(
      &s, 0, "cube",
      [home](const Obs& o) {
        const Pose& c = o.Object("cube");
        return TopDownPose(c.translation() + Up(0.004), NearestYaw(Yaw(c), M_PI / 2, home));
      },
      0.0, 40.0, 0.2 + rng->Uniform(0.0, 0.05), grasp);
  s.Pause(rng->Uniform(0.6, 1.0));
}

void Stack(const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const double home = Yaw(first.arms[0].tcp_pose);
  auto grasp = std::make_shared<Grasp>();
  Pick(
      &s, 0, "cube_a",
      [home](const Obs& o) {
        const Pose& c = o.Object("cube_a");
        return TopDownPose(c.translation() + Up(0.004), NearestYaw(Yaw(c), M_PI / 2, home));
      },
      0.0, 40.0, 0.18 + rng->Uniform(0.0, 0.04), grasp);
  Place(
      &s, 0, "cube_a",
      [](const Obs& o) {
        const Pose& b = o.Object("cube_b");
        const Pose& a = o.Object("cube_a");
        // Faces aligned with the bottom cube, the turn the grasp allows that is smallest.
        const double yaw = NearestYaw(Yaw(b), M_PI / 2, Yaw(a));
        return Level(yaw, b.translation() + Up(0.03 + 0.0225 + 0.004));
      },
      0.18, 0.08, grasp);
}

void Can(const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const double home = Yaw(first.arms[0].tcp_pose);
  const Eigen::Vector3d bin(0.5, 0.2, 0.0);
  const Eigen::Vector3d spot =
      bin +
      Eigen::Vector3d(rng->Uniform(-0.03, 0.03), rng->Uniform(-0.03, 0.03), 0.01 + 0.06 + 0.012);
  auto grasp = std::make_shared<Grasp>();
  Pick(
      &s, 0, "can",
      [home](const Obs& o) { return TopDownPose(o.Object("can").translation() + Up(0.025), home); },
      0.0, 40.0, 0.22 + rng->Uniform(0.0, 0.04), grasp);
  Place(
      &s, 0, "can", [spot](const Obs& o) { return At(o.Object("can"), spot); }, 0.22, 0.08, grasp);
}

void Square(const Obs&, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const Eigen::Vector3d peg(0.55, 0.15, 0.0);
  auto grasp = std::make_shared<Grasp>();
  // The handle's centre, 7 cm along the nut's x from the ring's centre.
  Pick(
      &s, 0, "nut",
      [](const Obs& o) {
        const Pose& n = o.Object("nut");
        return TopDownPose(n * Eigen::Vector3d(0.07, 0.0, 0.012), Yaw(n));
      },
      0.0, 40.0, 0.2 + rng->Uniform(0.0, 0.03), grasp);
  auto over_peg = [peg](double z) {
    return [peg, z](const Obs& o) {
      const double yaw = NearestYaw(0.0, M_PI / 2, Yaw(o.Object("nut")));
      return Level(yaw, peg + Up(z));
    };
  };
  auto tool = [grasp](ArmScript::PoseFn nut) {
    return [grasp, nut](const Obs& o) { return ToolFor(nut(o), *grasp); };
  };
  // Over the peg, lined up, then down over it: the precise part, slowly.
  s.Move(tool(over_peg(0.17)), Pace::kTransport);
  s.MaybePause();
  s.Approach(tool(over_peg(0.112)), 0.03);
  s.Settle(0.002, 2.0);
  // Look again: the nut may have turned in the fingers on the way.
  for (int look = 0; look < 2; ++look) {
    MeasureGrasp(&s, 0, "nut", grasp);
    s.Move(tool(over_peg(0.112)), Pace::kFine);
    s.Settle(0.0015, 1.5);
  }
  s.Move(tool(over_peg(0.05)), Pace::kFine);
  s.Settle(0.004, 1.0);
  s.Grip(0.08, 20.0);
  s.Move(
      [](const Obs& o) {
        Pose p = o.arms[0].tcp_pose;
        p.translation().z() = 0.2;
        return p;
      },
      Pace::kApproach);
}

void StackingCups(const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const double home = Yaw(first.arms[0].tcp_pose);
  // Fingers close along x, across the line the cups stand on (tool x along y).
  const double yaw = NearestYaw(M_PI / 2, M_PI, home);
  // cup_b goes beside cup_a on the side it comes from (one answer per layout:
  // a rule like "towards the table's middle" flips with cup_a's noise when
  // cup_a stands in the middle, and a policy would blend the two).
  const double side =
      first.Object("cup_b").translation().y() < first.Object("cup_a").translation().y() ? -1.0
                                                                                        : 1.0;
  const double spacing = 0.068 + rng->Uniform(0.0, 0.004);
  auto cup_grasp = [yaw](const std::string& cup) {
    return [yaw, cup](const Obs& o) {
      return TopDownPose(o.Object(cup).translation() + Up(-0.022), yaw);
    };
  };
  auto grasp_b = std::make_shared<Grasp>(), grasp_c = std::make_shared<Grasp>();
  Pick(&s, 0, "cup_b", cup_grasp("cup_b"), 0.0, 15.0, 0.22, grasp_b);
  Place(
      &s, 0, "cup_b",
      [side, spacing](const Obs& o) {
        return At(o.Object("cup_b"),
                  o.Object("cup_a").translation() + Eigen::Vector3d(0, side * spacing, 0.003));
      },
      0.22, 0.08, grasp_b);
  Pick(&s, 0, "cup_c", cup_grasp("cup_c"), 0.0, 15.0, 0.26, grasp_c);
  Place(
      &s, 0, "cup_c",
      [](const Obs& o) {
        const Eigen::Vector3d mid =
            (o.Object("cup_a").translation() + o.Object("cup_b").translation()) / 2;
        return At(o.Object("cup_c"), mid + Up(0.07 + 0.004));
      },
      0.26, 0.08, grasp_c);
}

void PlateFruits(const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const double home = Yaw(first.arms[0].tcp_pose);
  // Fingers close along x (tool x along y), clear of the other fruit.
  const double yaw = NearestYaw(M_PI / 2, M_PI, home);
  const Eigen::Vector3d plate(0.5, 0.2, 0.0);
  const double z_on_plate = 0.006 + 0.03 + 0.006;
  int k = 0;
  for (const std::string fruit : {"apple", "orange"}) {
    auto grasp = std::make_shared<Grasp>();
    const Eigen::Vector3d spot =
        plate + Eigen::Vector3d(rng->Uniform(-0.01, 0.01), (k == 0 ? -0.04 : 0.04), z_on_plate);
    Pick(
        &s, 0, fruit,
        [yaw, fruit](const Obs& o) {
          return TopDownPose(o.Object(fruit).translation() + Up(0.004), yaw);
        },
        0.0, 25.0, 0.2, grasp);
    Place(
        &s, 0, fruit, [fruit, spot](const Obs& o) { return At(o.Object(fruit), spot); }, 0.2, 0.08,
        grasp);
    ++k;
  }
}

// ------------------------------------------------------------ bimanual

void BimanualServe(const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& a = (*arms)[0];
  ArmScript& b = (*arms)[1];
  const double home_a = Yaw(first.arms[0].tcp_pose);
  const double home_b = Yaw(first.arms[1].tcp_pose);
  const Eigen::Vector3d meet(0.02 + rng->Uniform(-0.02, 0.02), -0.05 + rng->Uniform(-0.02, 0.02),
                             0.16);
  const Eigen::Vector3d serve(0.1 + rng->Uniform(-0.02, 0.02), 0.3 + rng->Uniform(-0.02, 0.02),
                              0.004);

  // arm_b: the bowl by its rim, on the wall slab facing arm_b.
  auto bowl_grasp = [home_b](const Obs& o) {
    const Pose& bowl = o.Object("bowl");
    const double towards_b = std::atan2(-bowl.translation().y(), 0.7 - bowl.translation().x());
    // Slabs sit every 2 pi / 16 in the bowl's frame; take the one nearest.
    const double slab =
        Yaw(bowl) + std::round(Wrap(towards_b - Yaw(bowl)) / (M_PI / 8)) * (M_PI / 8);
    const Eigen::Vector3d radial(std::cos(slab), std::sin(slab), 0.0);
    const double rim_r = 0.07 - 0.0025;
    return TopDownPose(bowl.translation() + rim_r * radial + Up(0.05 - 0.016),
                       NearestYaw(slab + M_PI / 2, M_PI, home_b));
  };
  auto bowl_held = std::make_shared<Grasp>();
  b.Grip(0.045, 20.0);
  Pick(&b, 1, "bowl", bowl_grasp, 0.0, 80.0, 0.14, bowl_held, 0.05);
  b.Move(
      [=](const Obs& o) {
        Pose level = o.Object("bowl");
        level.linear() = Eigen::AngleAxisd(Yaw(level), Eigen::Vector3d::UnitZ()).toRotationMatrix();
        return ToolFor(At(level, meet), *bowl_held);
      },
      Pace::kTransport);
  b.Settle(0.005, 1.5);
  b.Signal("bowl_ready");
  b.WaitFor("peach_in");
  b.Pause(rng->Uniform(0.2, 0.5));
  Place(
      &b, 1, "bowl",
      [serve](const Obs& o) {
        Pose level = o.Object("bowl");
        level.linear() = Eigen::AngleAxisd(Yaw(level), Eigen::Vector3d::UnitZ()).toRotationMatrix();
        return At(level, serve);
      },
      0.16, 0.045, bowl_held, 0.04);

  // arm_a: the peach, over the held bowl, dropped in.
  auto peach_held = std::make_shared<Grasp>();
  Pick(
      &a, 0, "peach",
      [home_a](const Obs& o) {
        return TopDownPose(o.Object("peach").translation() + Up(0.004), home_a);
      },
      0.0, 25.0, 0.22, peach_held);
  a.Move(
      [=](const Obs& o) {
        return ToolFor(At(o.Object("peach"), meet + Eigen::Vector3d(-0.08, 0, 0.14)), *peach_held);
      },
      Pace::kTransport);
  a.WaitFor("bowl_ready");
  a.Approach(
      [=](const Obs& o) {
        return ToolFor(
            At(o.Object("peach"), o.Object("bowl").translation() + Up(0.005 + 0.03 + 0.03)),
            *peach_held);
      },
      0.05);
  a.Settle(0.004, 1.5);
  a.Grip(0.085, 20.0);
  a.Move(
      [](const Obs& o) {
        Pose p = o.arms[0].tcp_pose;
        p.translation() += Eigen::Vector3d(-0.12, 0, 0.1);
        return p;
      },
      Pace::kApproach);
  a.Signal("peach_in");
}

// ------------------------------------------------------ articulated tasks

// Mug Cleanup's cabinet (worlds/assets/cabinet_drawer.urdf): the drawer's
// frame is the slide's origin, 2.25 cm above the cabinet's base, moved by q
// along the cabinet's -x; in it, the handle's crossbar centre and the
// drawer's floor.
constexpr double kSlideOriginZ_m = 0.0225;
const Eigen::Vector3d kCrossbar_m(-0.2005, 0.0, 0.08);
constexpr double kCrossbarDepth_m = 0.015, kDrawerFloorZ_m = 0.01;
const char* const kDrawerSlide = "cabinet/drawer_slide";

// Over `target` (transport_dz_m above it), a fine approach from hover_m,
// wait for the arm (settle_m), close the fingers fully with force_n and let
// the grip build up: a handle or a cloth's corner taken between the pads.
void PinchFromAbove(ArmScript* s, ArmScript::PoseFn target, double transport_dz_m, double hover_m,
                    double settle_m, double force_n) {
  s->Move(Above(target, transport_dz_m), Pace::kTransport);
  s->MaybePause();
  s->Approach(target, hover_m);
  s->Settle(settle_m, 1.5);
  s->Grip(0.0, force_n);
  s->Pause(0.3);
}

// Open the drawer by its handle, put the mug in it, push the drawer shut.
void MugCleanup(const WorldSpec& world, const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const Pose base = FindArticulation(world, "cabinet")->base_pose;  // checked by MakeDemonstrator
  auto drawer = [base](double q) {
    return Pose(base * Eigen::Translation3d(-q, 0, kSlideOriginZ_m));
  };
  // The fingers close along the cabinet's y: across the crossbar's ends,
  // and across the mug.
  const double yaw = NearestYaw(Yaw(base), M_PI, Yaw(first.arms[0].tcp_pose));
  auto in_drawer = [drawer, yaw](const Eigen::Vector3d& p, double q) {
    return TopDownPose(drawer(q) * p, yaw);
  };
  const double open_q = 0.17 + rng->Uniform(0.0, 0.02);

  // Open: grasp the crossbar and pull the drawer out to open_q.
  auto handle = [in_drawer](const Obs& o) { return in_drawer(kCrossbar_m, o.Joint(kDrawerSlide)); };
  PinchFromAbove(&s, handle, 0.12, 0.06, 0.004, 30.0);
  s.Move([in_drawer, open_q](const Obs&) { return in_drawer(kCrossbar_m, open_q); }, Pace::kFine);
  s.Settle(0.01, 1.5);
  s.Grip(0.08, 20.0);
  s.Move(Above([](const Obs& o) { return o.arms[0].tcp_pose; }, 0.1), Pace::kApproach);
  s.MaybePause();

  // The mug into the drawer, on its floor, near the middle of what shows.
  auto grasp = std::make_shared<Grasp>();
  Pick(
      &s, 0, "mug",
      [yaw](const Obs& o) { return TopDownPose(o.Object("mug").translation() + Up(0.045), yaw); },
      0.0, 20.0, 0.24 + rng->Uniform(0.0, 0.03), grasp);
  const Eigen::Vector3d spot(-0.09 + rng->Uniform(-0.01, 0.01), rng->Uniform(-0.03, 0.03),
                             kDrawerFloorZ_m + 0.003);
  Place(
      &s, 0, "mug",
      [drawer, spot](const Obs& o) {
        return At(o.Object("mug"), drawer(o.Joint(kDrawerSlide)) * spot);
      },
      0.24, 0.08, grasp);

  // Shut: closed fingers 2.25 cm in front of the crossbar, then push it
  // home: the tool point where the fingers would touch the crossbar with
  // the drawer 2.5 cm past closed, so the low-gain arm (150 N/m) presses it
  // against its stop with about 3.75 N, more than the slide's 1.5 N
  // friction. The fingers touch the crossbar with the tool point half the
  // crossbar's depth and half a finger's thickness (2.1 cm) in front of its
  // centre.
  s.Grip(0.0, 20.0);
  const Eigen::Vector3d touching =
      kCrossbar_m - Eigen::Vector3d(kCrossbarDepth_m / 2 + 0.0105, 0, 0);
  const Eigen::Vector3d before_bar = touching - Eigen::Vector3d(0.0225, 0, 0);
  auto push_from = [in_drawer, before_bar](const Obs& o) {
    return in_drawer(before_bar, o.Joint(kDrawerSlide));
  };
  s.Move(Above(push_from, 0.1), Pace::kTransport);
  s.Approach(push_from, 0.05);
  s.Settle(0.004, 1.5);
  s.Move([in_drawer, touching](const Obs&) { return in_drawer(touching, -0.025); },
         Pace::kApproach);
  s.Settle(0.03, 1.5);
  s.Move([in_drawer, before_bar](const Obs&) { return in_drawer(before_bar, 0.05); },
         Pace::kApproach);
  s.Move(Above([](const Obs& o) { return o.arms[0].tcp_pose; }, 0.1), Pace::kApproach);
  s.Pause(rng->Uniform(0.6, 1.0));
}

// Baking's oven (worlds/assets/combi_oven.urdf), in its frame: the rack's
// top, the front face, and the door's hinge (the door's mid-plane 1 cm in
// front of the face, the panel along +y from the hinge when closed, 2 cm
// thick).
constexpr double kRackTopZ_m = 0.10, kOvenFrontX_m = -0.17;
const Eigen::Vector2d kHinge_m(-0.18, -0.17);
constexpr double kDoorHalfThickness_m = 0.01;
const char* const kDoorHinge = "oven/door_hinge";
// The hand's half depth across its fingers' closing axis (the 4.5 cm box of
// panda_hand): with the fingers closing along the door, the hand's flat side
// meets the door's face.
constexpr double kHandHalfDepth_m = 0.0225;
// Where the closing push meets the door (from its hinge: the hand's 20 cm
// clear of the handle at 31 cm), and the tool's distance from the door's
// mid-plane when the hand touches it.
constexpr double kPushRadius_m = 0.17, kContact_m = kHandHalfDepth_m + kDoorHalfThickness_m;

// Put the bowl on the rack, then push the door shut round its arc.
void Baking(const WorldSpec& world, const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const Pose oven = FindArticulation(world, "oven")->base_pose;  // checked by MakeDemonstrator
  const double oven_yaw = Yaw(oven);
  const double home = Yaw(first.arms[0].tcp_pose);
  // Fingers close along the oven's y: across the bowl, and the hand's 20 cm
  // width along the chamber's 30 cm.
  const double yaw = NearestYaw(oven_yaw, M_PI, home);
  auto in_oven = [oven](double x, double y, double z) {
    return Eigen::Vector3d(oven * Eigen::Vector3d(x, y, z));
  };

  // Pick the bowl across its body, 3 cm above its bottom (its rim is 5 cm).
  constexpr double kGraspZ_m = 0.03;
  auto grasp = std::make_shared<Grasp>();
  const double carry_z_m = kRackTopZ_m + 0.035 + kGraspZ_m + rng->Uniform(0.0, 0.015);
  Pick(
      &s, 0, "bowl",
      [yaw](const Obs& o) {
        return TopDownPose(o.Object("bowl").translation() + Up(kGraspZ_m), yaw);
      },
      0.0, 20.0, carry_z_m + 0.03, grasp);

  // In front of the opening at the carrying height, then straight in over
  // the spot, down onto the rack, and let go.
  const double spot_x = kOvenFrontX_m + 0.095 + rng->Uniform(-0.01, 0.01);
  const double spot_y = rng->Uniform(-0.015, 0.015);
  auto bowl_at = [grasp](const Eigen::Vector3d& p) {
    return [grasp, p](const Obs& o) { return ToolFor(At(o.Object("bowl"), p), *grasp); };
  };
  // carry_z_m is the tool point's height above the oven's floor line (the
  // oven stands on the table, at z 0, as Pick's lift height assumes).
  s.Move(bowl_at(in_oven(kOvenFrontX_m - 0.13, spot_y, carry_z_m - kGraspZ_m)), Pace::kTransport);
  s.MaybePause();
  s.Move(bowl_at(in_oven(spot_x, spot_y, carry_z_m - kGraspZ_m)), Pace::kApproach);
  auto on_rack = bowl_at(in_oven(spot_x, spot_y, kRackTopZ_m + 0.002));
  s.Approach(on_rack, carry_z_m - kGraspZ_m - kRackTopZ_m);
  s.Settle(0.003, 1.5);
  s.Grip(0.08, 20.0);
  s.Pause(0.2);
  // Up until the fingertips clear the rim, out of the chamber.
  auto tcp_at = [yaw](const Eigen::Vector3d& p) {
    return [yaw, p](const Obs&) { return TopDownPose(p, yaw); };
  };
  const double clear_z_m = in_oven(0, 0, kRackTopZ_m + 0.065).z();
  s.Move(
      [clear_z_m](const Obs& o) {
        Pose p = o.arms[0].tcp_pose;
        p.translation().z() = clear_z_m;
        return p;
      },
      Pace::kFine);
  s.Move(tcp_at(in_oven(kOvenFrontX_m - 0.13, spot_y, kRackTopZ_m + 0.065)), Pace::kApproach);

  // Shut the door: fingers closed, over its top to its outer side, then
  // press its face 17 cm from the hinge and follow the arc to 0.06 rad
  // past closed (the stop holds it at 0). The tool stands off the door's
  // mid-plane by the hand's half depth and the door's half thickness, less
  // the press.
  s.Grip(0.0, 20.0);
  const double push_z_m = 0.30 + rng->Uniform(0.0, 0.03);
  const double over_z_m = 0.62;
  // The fingers along the door: the branch of yaw chosen once, at the
  // middle of the sweep, so the wrist turns continuously with the door.
  const double door_yaw0 = NearestYaw(oven_yaw + 0.8, M_PI, home) - 0.8;
  auto against_door = [in_oven, door_yaw0](double q, double standoff_m, double z_m) {
    const Eigen::Vector2d along(-std::sin(q), std::cos(q)), out(-std::cos(q), -std::sin(q));
    const Eigen::Vector2d p = kHinge_m + kPushRadius_m * along + standoff_m * out;
    Eigen::Vector3d w = in_oven(p.x(), p.y(), 0.0);
    w.z() = z_m;
    return TopDownPose(w, door_yaw0 + q);
  };
  const double q0 = first.Joint(kDoorHinge);
  s.Move(
      [over_z_m](const Obs& o) {
        Pose p = o.arms[0].tcp_pose;
        p.translation().z() = over_z_m;
        return p;
      },
      Pace::kApproach);
  s.Move(
      [=](const Obs& o) { return against_door(o.Joint(kDoorHinge), kContact_m + 0.06, over_z_m); },
      Pace::kTransport);
  s.Move(
      [=](const Obs& o) { return against_door(o.Joint(kDoorHinge), kContact_m + 0.06, push_z_m); },
      Pace::kApproach);
  s.MaybePause();
  s.Move([=](const Obs& o) { return against_door(o.Joint(kDoorHinge), kContact_m, push_z_m); },
         Pace::kFine);
  s.Settle(0.004, 1.0);
  const double press_m = rng->Uniform(0.004, 0.007);
  constexpr int kWaypoints = 8;
  for (int k = 1; k <= kWaypoints; ++k) {
    const double q = q0 + (-0.06 - q0) * k / kWaypoints;
    s.Move([=](const Obs&) { return against_door(q, kContact_m - press_m, push_z_m); },
           Pace::kApproach);
  }
  s.Settle(0.01, 1.0);
  s.Move([=](const Obs&) { return against_door(0.0, kContact_m + 0.08, push_z_m); },
         Pace::kApproach);
  s.Move(Above([](const Obs& o) { return o.arms[0].tcp_pose; }, 0.1), Pace::kApproach);
  s.Pause(rng->Uniform(0.6, 1.0));
}

// ------------------------------------------------------------ cloth tasks

// Folding Cloth: fold the cloth in half, its -y edge onto its +y edge, one
// corner at a time. A corner is pinched from above with the tool point
// 1.1 cm over the table (the fingertips, 9 mm past it, just clear of it; the
// corner between the pads), lifted, carried over its partner corner in an
// arc and let go just above it.
void FoldingCloth(const WorldSpec&, const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const double home = Yaw(first.arms[0].tcp_pose);
  // Fingers close across the fold line (along x), so the pads pinch the
  // corner from its two sides along the edge.
  const double yaw = NearestYaw(M_PI / 2, M_PI, home);
  constexpr double kPinchZ_m = 0.011;
  for (const auto& [from, to] : {std::pair<const char*, const char*>{"cloth/c00", "cloth/c01"},
                                 {"cloth/c10", "cloth/c11"}}) {
    const std::string corner = from, partner = to;
    auto pinch = [corner, yaw](const Obs& o) {
      Eigen::Vector3d p = o.ClothPoint(corner);
      p.z() = kPinchZ_m;
      return TopDownPose(p, yaw);
    };
    s.Grip(0.04, 20.0);
    PinchFromAbove(&s, pinch, 0.1, 0.05, 0.003, 20.0);
    // Up, over the partner corner in two moves (half way at the arc's top),
    // and down to just above it.
    const double lift = 0.1 + rng->Uniform(0.0, 0.03);
    s.Move(Above(pinch, lift), Pace::kApproach);
    s.Move(
        [corner, partner, yaw, lift](const Obs& o) {
          Eigen::Vector3d p = (o.ClothPoint(corner) + o.ClothPoint(partner)) / 2;
          p.z() = lift + 0.05;
          return TopDownPose(p, yaw);
        },
        Pace::kApproach);
    auto over_partner = [partner, yaw](const Obs& o) {
      Eigen::Vector3d p = o.ClothPoint(partner);
      p.z() = kPinchZ_m + 0.01;
      return TopDownPose(p, yaw);
    };
    s.Move(Above(over_partner, 0.06), Pace::kApproach);
    s.Move(over_partner, Pace::kFine);
    s.Settle(0.004, 1.5);
    s.Grip(0.04, 20.0);
    s.Pause(0.2);
    s.Move(Above(over_partner, 0.1), Pace::kApproach);
  }
  s.Pause(rng->Uniform(0.6, 1.0));
}

// ------------------------------------------------------------ board tasks

// Wiping Board: pick the eraser up across its narrow side, set it down just
// past the end of the line nearer to it, press it onto the board and wipe
// along the line to past its far end and back, then lift it. The press is
// the low-gain arm commanded 4.5 to 6 mm below where the eraser's face
// meets the board: 6 to 8 N (the teleop gains act through the arm's
// task-space inertia, about 1.3 kN/m at the board), over the line's 2 N.
void WipingBoard(const WorldSpec& world, const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const ObjectSpec& eraser =
      world.objects[static_cast<size_t>(IndexOfName(world.objects, "eraser"))];
  const double half_height_m = eraser.shape.box_size_m.z() / 2;
  const double yaw = NearestYaw(Yaw(first.Object("eraser")), M_PI, Yaw(first.arms[0].tcp_pose));
  auto grasp = std::make_shared<Grasp>();
  Pick(
      &s, 0, "eraser",
      [yaw](const Obs& o) {
        return TopDownPose(o.Object("eraser").translation() + Up(0.005), yaw);
      },
      0.0, 60.0, 0.10 + rng->Uniform(0.0, 0.03), grasp);

  // The tool pose that holds the eraser's face dz_m above `board_point`,
  // the tool pointing down at the grasp's yaw.
  auto tool_over = [grasp, yaw, half_height_m](const Eigen::Vector3d& board_point, double dz_m) {
    Pose held = TopDownPose(Eigen::Vector3d::Zero(), yaw) * grasp->tcp_to_object;
    held.translation() = board_point + Up(half_height_m + dz_m);
    return ToolFor(held, *grasp);
  };
  // Along the line from its end nearer the eraser (t 0) to the other
  // (t 1), overshooting each end by `past_m`.
  const MarkObservation& line = first.Mark("line");
  const Eigen::Vector3d eraser_at = first.Object("eraser").translation();
  const bool from_start = (line.start_m - eraser_at).norm() <= (line.end_m - eraser_at).norm();
  const double past_m = 0.008 + rng->Uniform(0.0, 0.006);
  auto on_line = [from_start, past_m](const Obs& o, double t) {
    const MarkObservation& m = o.Mark("line");
    const Eigen::Vector3d a = from_start ? m.start_m : m.end_m,
                          b = from_start ? m.end_m : m.start_m;
    return Eigen::Vector3d(a + t * (b - a) + (2 * t - 1) * past_m * (b - a).normalized());
  };
  const double press_m = rng->Uniform(0.0045, 0.006);
  auto at = [tool_over, on_line](double t, double dz_m) {
    return [tool_over, on_line, t, dz_m](const Obs& o) { return tool_over(on_line(o, t), dz_m); };
  };
  s.Move(at(0, 0.06), Pace::kTransport);
  s.MaybePause();
  s.Move(at(0, 0.005), Pace::kApproach);
  s.Settle(0.004, 1.5);
  s.Move(at(0, -press_m), Pace::kFine);
  s.Pause(0.2);
  s.Move(at(1, -press_m), Pace::kApproach);
  s.Move(at(0, -press_m), Pace::kApproach);
  s.Move(at(0, 0.08), Pace::kApproach);
  s.Pause(rng->Uniform(0.6, 1.0));
}

// ------------------------------------------------------------ soft tasks

// Where a soft object hangs from a top-down tool: its fitted centre's
// horizontal offset from the tool point in the tool's yaw frame, and its
// yaw less the tool's. (A soft object's fitted frame pitches as its ends
// droop; a placement that put that frame level would tilt the tool.)
struct HangingGrasp {
  Eigen::Vector2d offset_m = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
};

void MeasureHanging(ArmScript* s, const std::string& object,
                    const std::shared_ptr<HangingGrasp>& grasp) {
  s->Do([=](const Obs& o) {
    const Pose tcp = o.arms[0].tcp_pose, b = o.Object(object);
    const double tool_yaw = Yaw(tcp);
    grasp->offset_m = Eigen::Rotation2Dd(-tool_yaw) *
                      Eigen::Vector2d((b.translation() - tcp.translation()).head<2>());
    grasp->yaw_rad = Wrap(Yaw(b) - tool_yaw);
  });
}

// A gentle grip: a soft breast squeezed harder folds round the fingers.
constexpr double kBreastGrip_n = 4.0;
constexpr double kBreastPinchZ_m = 0.0105;  // the pads' lower ends 5.5 mm over the table

// Pack Chicken: two soft breasts into the container, side by side along
// its length: breast_a into the +y half, breast_b (lying across) turned a
// quarter turn on the way into the -y half. Each is pinched across its
// width at its middle, lifted, carried over its half at its new yaw,
// looked at again, lowered and let go.
void PackChicken(const WorldSpec& world, const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  ArmScript& s = (*arms)[0];
  const BodySpec& box = world.scenery[static_cast<size_t>(IndexOfName(world.scenery, "container"))];
  const double box_yaw = Yaw(box.pose);
  const double home = Yaw(first.arms[0].tcp_pose);
  // The container's floor top and its halves' centres, 3.6 cm off its
  // long axis: breasts are at most 5.8 cm wide, and the finger outside
  // each, 4.25 cm from its centre, clears the container's wall (8.5 cm
  // from the axis) by 6 mm.
  const double floor_top_m = box.pose.translation().z() + 0.006;
  for (const auto& [name, side] :
       {std::pair<const char*, double>{"breast_a", 1.0}, {"breast_b", -1.0}}) {
    const std::string breast = name;
    // Across its width: the fingers close along the breast's y.
    auto pinch = [breast, home](const Obs& o) {
      const Pose b = o.Object(breast);
      Eigen::Vector3d p = b.translation();
      p.z() = kBreastPinchZ_m;
      return TopDownPose(p, NearestYaw(Yaw(b), M_PI, home));
    };
    PinchFromAbove(&s, pinch, 0.10, 0.05, 0.004, kBreastGrip_n);
    auto grasp = std::make_shared<HangingGrasp>();
    MeasureHanging(&s, breast, grasp);
    const double carry_z_m = 0.11 + rng->Uniform(0.0, 0.03);
    s.Move(Above([](const Obs& o) { return o.arms[0].tcp_pose; }, 0.08), Pace::kApproach);
    // The tool that puts the breast's centre over its half with its length
    // along the container's (of the two yaws that do, the one nearer its
    // own), the tool point dz_m above where it pinched it on the table.
    const Eigen::Vector3d slot =
        box.pose * Eigen::Vector3d(rng->Uniform(-0.004, 0.004), side * 0.036, 0.0);
    auto placed = [=](const Obs& o, double dz_m) {
      const double breast_yaw = NearestYaw(box_yaw, M_PI, Yaw(o.Object(breast)));
      const double tool_yaw = breast_yaw - grasp->yaw_rad;
      const Eigen::Vector2d xy = slot.head<2>() - Eigen::Rotation2Dd(tool_yaw) * grasp->offset_m;
      return TopDownPose(Eigen::Vector3d(xy.x(), xy.y(), floor_top_m + kBreastPinchZ_m + dz_m),
                         tool_yaw);
    };
    s.Move([=](const Obs& o) { return placed(o, carry_z_m); }, Pace::kTransport);
    s.MaybePause();
    // The first goes down until it nearly rests on the floor. The second
    // is let go from 2.5 cm up, so that its fingers, outside it, open above
    // the first breast: there is no room for a finger between the two.
    const double release_dz_m = side > 0 ? 0.004 : 0.025;
    // Over its half, look again: a breast swings in the fingers on the way.
    s.Move([=](const Obs& o) { return placed(o, release_dz_m + 0.04); }, Pace::kApproach);
    s.Settle(0.003, 1.5);
    s.Pause(0.3);
    MeasureHanging(&s, breast, grasp);
    s.Approach([=](const Obs& o) { return placed(o, release_dz_m); }, 0.03);
    s.Settle(0.004, 1.0);
    // Open just enough to let go (the pins release once the fingers open
    // past their gap), not into the container's wall or the other breast.
    s.Grip(0.065, kBreastGrip_n);
    s.Pause(0.3);
    s.Move(Above([](const Obs& o) { return o.arms[0].tcp_pose; }, 0.1), Pace::kApproach);
  }
  s.Pause(rng->Uniform(0.6, 1.0));
}

struct TaskEntry {
  const char* name;
  int arms;
  std::vector<std::string> objects;
  std::vector<std::string> articulations;
  std::vector<std::string> cloths;
  std::vector<std::string> marks;
  // The task's script; articulated tasks read the world's fixtures.
  std::function<void(const WorldSpec&, const Obs&, std::vector<ArmScript>*, Rng*)> build;
  std::vector<std::string> scenery = {};
};

// A script that needs nothing of the world but its objects.
template <void (*Script)(const Obs&, std::vector<ArmScript>*, Rng*)>
void IgnoringWorld(const WorldSpec&, const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
  Script(first, arms, rng);
}

const std::vector<TaskEntry>& Tasks() {
  static const std::vector<TaskEntry> tasks = {
      {"lift", 1, {"cube"}, {}, {}, {}, IgnoringWorld<Lift>},
      {"stack", 1, {"cube_a", "cube_b"}, {}, {}, {}, IgnoringWorld<Stack>},
      {"can", 1, {"can"}, {}, {}, {}, IgnoringWorld<Can>},
      {"square", 1, {"nut"}, {}, {}, {}, IgnoringWorld<Square>},
      {"stacking_cups", 1, {"cup_a", "cup_b", "cup_c"}, {}, {}, {}, IgnoringWorld<StackingCups>},
      {"plate_fruits", 1, {"apple", "orange"}, {}, {}, {}, IgnoringWorld<PlateFruits>},
      {"bimanual_serve", 2, {"peach", "bowl"}, {}, {}, {}, IgnoringWorld<BimanualServe>},
      {"mug_cleanup", 1, {"mug"}, {"cabinet"}, {}, {}, MugCleanup},
      {"baking", 1, {"bowl"}, {"oven"}, {}, {}, Baking},
      {"folding_cloth", 1, {}, {}, {"cloth"}, {}, FoldingCloth},
      {"wiping_board", 1, {"eraser"}, {}, {}, {"line"}, WipingBoard},
      {"pack_chicken", 1, {"breast_a", "breast_b"}, {}, {}, {}, PackChicken, {"container"}},
  };
  return tasks;
}

}  // namespace

std::vector<std::string> DemonstratorTasks() {
  std::vector<std::string> names;
  for (const auto& t : Tasks()) names.push_back(t.name);
  return names;
}

std::unique_ptr<Demonstrator> MakeDemonstrator(const std::string& task, const WorldSpec& world) {
  for (const auto& t : Tasks()) {
    if (task != t.name) continue;
    SAIL_THROW_UNLESS(static_cast<int>(world.robots.size()) == t.arms,
                      "demonstrator '" << task << "' drives " << t.arms << " arm(s); world '"
                                       << world.name << "' has " << world.robots.size());
    for (const auto& o : t.objects) {
      SAIL_THROW_UNLESS(IndexOfName(world.objects, o) >= 0,
                        "demonstrator '" << task << "' needs object '" << o << "', which world '"
                                         << world.name << "' does not have");
    }
    for (const auto& a : t.articulations)
      SAIL_THROW_UNLESS(FindArticulation(world, a) != nullptr,
                        "demonstrator '" << task << "' needs articulation '" << a
                                         << "', which world '" << world.name
                                         << "' does not have (articulations: "
                                         << ArticulationNames(world) << ")");
    for (const auto& c : t.cloths)
      SAIL_THROW_UNLESS(FindCloth(world, c) != nullptr,
                        "demonstrator '" << task << "' needs cloth '" << c << "', which world '"
                                         << world.name << "' does not have");
    for (const auto& b : t.scenery)
      SAIL_THROW_UNLESS(IndexOfName(world.scenery, b) >= 0,
                        "demonstrator '" << task << "' needs scenery '" << b << "', which world '"
                                         << world.name << "' does not have");
    for (const auto& m : t.marks)
      SAIL_THROW_UNLESS(FindMark(world, m) != nullptr,
                        "demonstrator '" << task << "' needs marks '" << m << "', which world '"
                                         << world.name << "' does not have");
    const auto build = t.build;
    return std::make_unique<ScriptedDemonstrator>(
        t.arms, [build, world](const Obs& first, std::vector<ArmScript>* arms, Rng* rng) {
          build(world, first, arms, rng);
        });
  }
  const std::string known = Join(DemonstratorTasks());
  SAIL_THROW("unknown task '" << task << "' (tasks: " << known << ")");
}

}  // namespace sail::worlds
