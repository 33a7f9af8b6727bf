// `sail collect` as a user runs it: a dataset `sail dataset info` reads, and
// a collection stopped with Ctrl-C (SIGINT) that leaves a valid file with
// every demo finished before the interrupt.
#include <gtest/gtest.h>

#include <filesystem>

#include "process.h"
#include "sail/dataset/dataset.h"

namespace sail {
namespace {

std::string Temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("sail_collect_" + std::to_string(getpid()) + "_" + name))
      .string();
}

TEST(Collect, WritesADatasetThatInfoReads) {
  const std::string out = Temp("lift.hdf5");
  testing::ChildProcess collect(
      {SAIL_EXECUTABLE, "collect", "--task", "lift", "--demos", "2", "--out", out}, Temp("c.log"));
  ASSERT_TRUE(collect.Wait(120.0)) << collect.log();
  EXPECT_EQ(collect.exit_code(), 0) << collect.log();
  EXPECT_NE(collect.log().find("lift: 2 demos"), std::string::npos) << collect.log();
  testing::ChildProcess info({SAIL_EXECUTABLE, "dataset", "info", out}, Temp("i.log"));
  ASSERT_TRUE(info.Wait(30.0));
  EXPECT_EQ(info.exit_code(), 0) << info.log();
  EXPECT_NE(info.log().find("task lift, world lift, 2 demos"), std::string::npos) << info.log();
  EXPECT_NE(info.log().find("robot0_eef_pos"), std::string::npos) << info.log();
  // Collecting again onto the same file is refused and loses nothing.
  testing::ChildProcess again(
      {SAIL_EXECUTABLE, "collect", "--task", "lift", "--demos", "1", "--out", out},
      Temp("again.log"));
  ASSERT_TRUE(again.Wait(60.0)) << again.log();
  EXPECT_NE(again.exit_code(), 0);
  EXPECT_NE(again.log().find("already exists; sail collect does not overwrite a dataset"),
            std::string::npos)
      << again.log();
  EXPECT_EQ(dataset::DatasetReader(out).demo_names().size(), 2u);
  std::filesystem::remove(out);
}

TEST(Collect, AnInterruptedCollectionLeavesAValidFile) {
  const std::string out = Temp("interrupted.hdf5");
  testing::ChildProcess collect(
      {SAIL_EXECUTABLE, "collect", "--task", "lift", "--demos", "40", "--out", out},
      Temp("int.log"));
  // Wait for a couple of demos to be written, then press Ctrl-C.
  const auto start = std::chrono::steady_clock::now();
  while (collect.running() && collect.log().find(" 2/40 ") == std::string::npos &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  collect.Signal(SIGINT);
  ASSERT_TRUE(collect.Wait(60.0)) << collect.log();
  EXPECT_EQ(collect.exit_code(), 0) << collect.log();
  EXPECT_NE(collect.log().find("interrupted"), std::string::npos) << collect.log();
  dataset::DatasetReader r(out);
  EXPECT_GE(r.demo_names().size(), 2u);
  EXPECT_LT(r.demo_names().size(), 40u);
  long long samples = 0;
  for (const auto& name : r.demo_names()) {
    const dataset::Demo d = r.Read(name);
    EXPECT_TRUE(d.success);
    samples += d.num_samples();
  }
  EXPECT_EQ(samples, r.total_samples());
  std::filesystem::remove(out);
}

}  // namespace
}  // namespace sail
