// sail_fuzz_seeds CORPUS_ROOT: writes a seed corpus per fuzz target from the
// files sail-sim ships (worlds, robot descriptions, checkpoint metadata,
// latency experiments) and from its own writers (a small dataset, a tiny
// checkpoint, serialized commands). scripts/fuzz.sh runs it before fuzzing.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>

#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/dataset/dataset.h"
#include "sail/protocol/dds.h"

namespace fs = std::filesystem;
using namespace sail;

namespace {

int CopyMatching(const fs::path& from, const std::string& ext, const fs::path& to, bool recurse) {
  int n = 0;
  auto take = [&](const fs::directory_entry& e) {
    if (!e.is_regular_file() || e.path().extension() != ext) return;
    const fs::path rel = fs::relative(e.path(), from);
    std::string name = rel.string();
    for (char& c : name)
      if (c == '/') c = '_';
    fs::copy_file(e.path(), to / name, fs::copy_options::overwrite_existing);
    ++n;
  };
  if (recurse) {
    for (const auto& e : fs::recursive_directory_iterator(from)) take(e);
  } else {
    for (const auto& e : fs::directory_iterator(from)) take(e);
  }
  return n;
}

dataset::Demo SmallDemo(int n, bool images, uint64_t seed) {
  dataset::Demo d;
  d.seed = seed;
  d.success = true;
  for (int t = 0; t < n; ++t) d.timestamps_s.push_back(0.05 * t);
  d.obs["robot0_eef_pos"] = dataset::RowMatrix::Constant(n, 3, 0.1);
  d.obs["object"] = dataset::RowMatrix::Constant(n, 7, 0.2);
  d.actions = dataset::RowMatrix::Constant(n, 10, 0.3);
  d.actions_reached = dataset::RowMatrix::Constant(n, 10, 0.31);
  if (images) {
    dataset::ImageStack s;
    s.height_px = 4;
    s.width_px = 4;
    s.rgb.assign(static_cast<size_t>(n) * 4 * 4 * 3, 128);
    d.images["front"] = s;
  }
  return d;
}

void WriteCommand(const fs::path& path, const protocol::JointCommandMsg& msg) {
  const std::vector<uint8_t> bytes = protocol::SerializeSample(msg);
  fuzz::WriteFile(path.string(), bytes.data(), bytes.size());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: sail_fuzz_seeds CORPUS_ROOT\n";
    return 2;
  }
  try {
    const fs::path root = argv[1];
    auto dir = [&](const std::string& target) {
      const fs::path d = root / target;
      fs::create_directories(d);
      return d;
    };
    int n = CopyMatching(DataPath("worlds"), ".yaml", dir("world"), false);
    std::cout << "world: " << n << " shipped worlds\n";
    n = CopyMatching(DataPath("robots"), ".urdf", dir("urdf"), true);
    std::cout << "urdf: " << n << " shipped robot descriptions\n";

    {
      const fs::path d = dir("dataset");
      const std::string env = R"({"task": "lift", "world": "franka_table"})";
      {
        dataset::DatasetWriter w((d / "two_demos.hdf5").string(), env);
        w.Append(SmallDemo(5, false, 1));
        w.Append(SmallDemo(3, false, 2));
      }
      {
        dataset::DatasetWriter w((d / "with_images.hdf5").string(), env);
        w.Append(SmallDemo(2, true, 3));
      }
      std::cout << "dataset: 2 written\n";
    }

    const std::string tiny = fuzz::WriteTinyCheckpoint((root / "tiny_checkpoint").string());
    {
      const fs::path d = dir("checkpoint_json");
      fs::copy_file(tiny + "/policy.json", d / "tiny.json", fs::copy_options::overwrite_existing);
      int shipped = 0;
      for (const auto& e : fs::directory_iterator(DataPath("policy/checkpoints")))
        if (fs::exists(e.path() / "policy.json")) {
          fs::copy_file(e.path() / "policy.json", d / (e.path().filename().string() + ".json"),
                        fs::copy_options::overwrite_existing);
          ++shipped;
        }
      std::cout << "checkpoint_json: the tiny checkpoint's and " << shipped << " shipped\n";
      fs::copy_file(tiny + "/model.pt", dir("checkpoint_weights") / "tiny.pt",
                    fs::copy_options::overwrite_existing);
      std::cout << "checkpoint_weights: the tiny checkpoint's ("
                << fs::file_size(tiny + "/model.pt") << " bytes)\n";
      fs::remove_all(tiny);
    }

    {
      const fs::path d = dir("latency_config");
      n = CopyMatching(DataPath("experiments/latency"), ".yaml", d, false);
      fuzz::WriteFile((d / "every_stream.yaml").string(),
                      "state: normal_s=0.005,0.001\ncommand: uniform_s=0.001,0.004\n"
                      "gripper: fixed_s=0.02,drop=0.01\ninference: histogram=histogram.txt\n"
                      "cameras:\n  all: fixed_s=0.033,burst=0.01:3\n  wrist: fixed_s=0.05\n");
      std::cout << "latency_config: " << n << " shipped and one with every stream\n";
      const fs::path h = dir("latency_histogram");
      fuzz::WriteFile((h / "measured.txt").string(),
                      "# inference delays, seconds\n0.081\n0.079\n0.094\n0.080\n0.120\n");
      std::cout << "latency_histogram: 1\n";
    }

    {
      const fs::path d = dir("joint_command");
      protocol::JointCommandMsg c;
      c.robot = "panda";
      c.tick = 2;
      c.seq = 1;
      c.stamp_s = 0.002;
      c.tau_nm = {0.0, -3.0, 0.0, 2.0, 0.0, 1.0, 0.0};
      c.gripper_width_m = 0.08;
      WriteCommand(d / "hold.bin", c);
      c.tau_nm = {87, -87, 87, -87, 12, -12, 12};
      c.gripper_width_m = 0.0;
      WriteCommand(d / "at_limits.bin", c);
      c.tau_nm = {1, 2, 3, 4, 5, 6};
      WriteCommand(d / "six_joints.bin", c);
      c.tau_nm = {0, std::numeric_limits<double>::quiet_NaN(), 0, 0, 0, 0, 0};
      WriteCommand(d / "nan.bin", c);
      std::cout << "joint_command: 4 serialized commands\n";
      // served_command: the same, and for a fresh episode's first tick (the
      // target serves one per input) one that acts and two rejected.
      const fs::path served = dir("served_command");
      for (const auto& seed : fs::directory_iterator(d))
        fs::copy_file(seed, served / seed.path().filename(), fs::copy_options::overwrite_existing);
      c.tick = 0;
      c.stamp_s = 0.0;
      c.tau_nm = {0.0, -3.0, 0.0, 2.0, 0.0, 1.0, 0.0};
      c.gripper_width_m = 0.04;
      WriteCommand(served / "first_tick.bin", c);
      c.gripper_width_m = 0.5;
      WriteCommand(served / "too_wide.bin", c);
      c.gripper_width_m = 0.04;
      c.robot = "ur5e";
      WriteCommand(served / "other_robot.bin", c);
      std::cout << "served_command: 7 serialized commands\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "sail_fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
