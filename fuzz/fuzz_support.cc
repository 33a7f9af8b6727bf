#include "fuzz_support.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>

#include "sail/common/check.h"
#include "sail/policy/config.h"
#include "sail/policy/policy.h"
#include "sail/policy/trainer.h"
#include "sail/policy/training_set.h"

namespace sail::fuzz {
namespace fs = std::filesystem;

namespace {

struct Scratch {
  std::string dir;
  Scratch() {
    const char* tmp = std::getenv("TMPDIR");
    const fs::path base = tmp && tmp[0] ? tmp : "/tmp";
    dir = (base / ("sail_fuzz_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

}  // namespace

const std::string& ScratchDir() {
  static Scratch scratch;
  return scratch.dir;
}

void WriteFile(const std::string& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) Fail("cannot write the fuzz input to " + path);
}

void WriteFile(const std::string& path, const std::string& text) {
  WriteFile(path, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Fail(const std::string& what) {
  std::cerr << "sail fuzz: invariant broken: " << what << std::endl;
  std::abort();
}

void ExpectNamesInput(const std::string& message, const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  if (message.find(name) == std::string::npos)
    Fail("the error does not name the input '" + path + "': " + message);
}

std::string WriteTinyCheckpoint(const std::string& dir) {
  policy::PolicyConfig c;
  c.obs_keys = {"o"};
  c.obs_horizon = 2;
  c.pred_horizon = 8;
  c.cond_horizon = 2;
  c.down_dims = {8, 16};
  c.group_norm_groups = 4;
  c.step_embed_dim = 8;
  c.kernel_size = 3;
  c.batch_size = 4;
  c.train_steps = 1;
  c.warmup_steps = 1;
  c.val_fraction = 0.0;
  c.val_every = 0;
  c.checkpoint_every = 0;
  c.threads = 1;
  policy::PolicyLayout layout;
  layout.task = "synthetic";
  layout.obs_keys = {"o"};
  layout.obs_key_dims = {2};
  layout.obs_dim = 2;
  layout.action_dim = 10;
  layout.action_source = policy::ActionSource::kCommanded;
  policy::DemoArrays demo;
  const int n = 16;
  demo.obs.resize(n, 2);
  demo.actions.resize(n, 10);
  for (int t = 0; t < n; ++t) {
    const double s = static_cast<double>(t) / (n - 1);
    demo.obs.row(t) << s, 1 - s;
    demo.actions.row(t) << 0.5 * s, 0.1, 0.2 + s, 1, 0, 0, 0, 1, 0, s < 0.5 ? 0.08 : 0.0;
  }
  demo.critical = Eigen::VectorXd::Zero(n);
  const policy::TrainingSet data = policy::TrainingSet::FromDemos({demo}, layout, c, 0);
  policy::TrainPolicy(data, c, dir, false);
  return dir;
}

void LoadAndPredict(const std::string& dir) {
  std::unique_ptr<policy::Policy> p;
  try {
    p = policy::LoadPolicy(dir);
  } catch (const Error& e) {
    ExpectNamesInput(e.what(), dir);
    return;
  }
  try {
    policy::PolicyInput in;
    in.obs = Eigen::MatrixXd::Constant(p->config().obs_horizon, p->layout().obs_dim, 0.5);
    const policy::PolicyOutput out = p->Predict(in, nullptr, 0.0, 1);
    SAIL_FUZZ_ASSERT(out.actions.rows() == p->config().pred_horizon,
                     "an accepted checkpoint predicted a chunk of the wrong length");
    SAIL_FUZZ_ASSERT(out.actions.allFinite(),
                     "an accepted checkpoint predicted non-finite actions");
  } catch (const Error&) {
  }
}

}  // namespace sail::fuzz
