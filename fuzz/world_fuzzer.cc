// World files (YAML): the loader, and the simulator built from what it accepts.
#include <cstdint>

#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/server/sim_world.h"
#include "sail/worlds/world_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sail;
  const std::string path = fuzz::ScratchDir() + "/world.yaml";
  fuzz::WriteFile(path, data, size);
  worlds::WorldSpec spec;
  try {
    spec = worlds::LoadWorldSpec(path);
  } catch (const Error& e) {
    fuzz::ExpectNamesInput(e.what(), path);
    return 0;
  }
  // An accepted world builds and steps, or is refused with a reason; it never
  // makes the simulator non-finite.
  try {
    server::SimWorld world(spec);
    world.Reset(1);
    for (int k = 0; k < 3; ++k) world.Step();
    for (int i = 0; i < world.num_robots(); ++i) {
      const server::RobotState s = world.robot(i).State();
      SAIL_FUZZ_ASSERT(s.q_rad.allFinite() && s.qd_rad_s.allFinite(),
                       "robot " + world.robot(i).name() + " of an accepted world went non-finite");
    }
    for (int i = 0; i < world.num_objects(); ++i) {
      const server::ObjectState o = world.object_state(i);
      SAIL_FUZZ_ASSERT(o.pose.translation().allFinite(),
                       "object " + std::to_string(i) + " of an accepted world went non-finite");
    }
  } catch (const Error&) {
  }
  return 0;
}
