// Datasets: round trip, the robomimic layout read back with the raw HDF5
// API, a writer killed between demos, and clear errors for bad files.
#include "sail/dataset/dataset.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "sail/common/check.h"

namespace sail::dataset {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("sail_dataset_" + std::to_string(getpid()) + "_" + name))
      .string();
}

Demo MakeDemo(int n, uint64_t seed, bool with_images) {
  Demo d;
  d.seed = seed;
  d.success = seed % 2 == 0;
  d.operator_speed = 1.0 + 0.01 * static_cast<double>(seed);
  for (int i = 0; i < n; ++i) d.timestamps_s.push_back(0.05 * i);
  d.actions = RowMatrix::Random(n, 10);
  d.actions_reached = RowMatrix::Random(n, 10);
  d.obs["robot0_eef_pos"] = RowMatrix::Random(n, 3);
  d.obs["object"] = RowMatrix::Random(n, 14);
  if (with_images) {
    ImageStack s;
    s.height_px = 4;
    s.width_px = 6;
    for (int i = 0; i < n * 4 * 6 * 3; ++i) s.rgb.push_back(static_cast<uint8_t>(i * 7 + seed));
    d.images["front"] = s;
  }
  return d;
}

TEST(Dataset, RoundTrip) {
  const std::string path = TempPath("round_trip.hdf5");
  const Demo a = MakeDemo(12, 4, true), b = MakeDemo(7, 5, false);
  {
    DatasetWriter w(path, R"({"env_name": "lift"})");
    w.Append(a);
    w.Append(b);
    EXPECT_EQ(w.total_samples(), 19);
  }
  DatasetReader r(path);
  EXPECT_EQ(r.env_args_json(), R"({"env_name": "lift"})");
  EXPECT_EQ(r.total_samples(), 19);
  ASSERT_EQ(r.demo_names(), (std::vector<std::string>{"demo_0", "demo_1"}));
  const Demo a2 = r.Read("demo_0", true);
  EXPECT_EQ(a2.seed, 4u);
  EXPECT_TRUE(a2.success);
  EXPECT_DOUBLE_EQ(a2.operator_speed, a.operator_speed);
  EXPECT_EQ(a2.timestamps_s, a.timestamps_s);
  EXPECT_EQ(a2.actions, a.actions);
  EXPECT_EQ(a2.actions_reached, a.actions_reached);
  EXPECT_EQ(a2.obs.at("object"), a.obs.at("object"));
  EXPECT_EQ(a2.obs.at("robot0_eef_pos"), a.obs.at("robot0_eef_pos"));
  ASSERT_EQ(a2.images.count("front"), 1u);
  EXPECT_EQ(a2.images.at("front").rgb, a.images.at("front").rgb);
  EXPECT_EQ(a2.images.at("front").frames(), 12);
  const Demo without = r.Read("demo_0", false);
  EXPECT_TRUE(without.images.empty());
  EXPECT_FALSE(r.Read("demo_1").success);
  std::filesystem::remove(path);
}

TEST(Dataset, RobomimicLayout) {
  const std::string path = TempPath("layout.hdf5");
  {
    DatasetWriter w(path, "{}");
    w.Append(MakeDemo(5, 1, true));
  }
  // Read with the plain HDF5 API, the way robomimic's h5py code would.
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  EXPECT_GT(H5Aexists_by_name(f, "data", "total", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(f, "data", "env_args", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(f, "data/demo_0", "num_samples", H5P_DEFAULT), 0);
  for (const char* p :
       {"data/demo_0/actions", "data/demo_0/actions_reached", "data/demo_0/obs/robot0_eef_pos",
        "data/demo_0/obs/object", "data/demo_0/obs/front_image"})
    EXPECT_GT(H5Lexists(f, p, H5P_DEFAULT), 0) << p;
  const hid_t set = H5Dopen2(f, "data/demo_0/obs/front_image", H5P_DEFAULT);
  const hid_t space = H5Dget_space(set);
  hsize_t dims[4] = {};
  ASSERT_EQ(H5Sget_simple_extent_ndims(space), 4);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  EXPECT_EQ(dims[0], 5u);
  EXPECT_EQ(dims[1], 4u);
  EXPECT_EQ(dims[2], 6u);
  EXPECT_EQ(dims[3], 3u);
  H5Sclose(space);
  H5Dclose(set);
  H5Fclose(f);
  std::filesystem::remove(path);
}

TEST(Dataset, AWriterKilledBetweenDemosLeavesTheWrittenDemos) {
  const std::string path = TempPath("killed.hdf5");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    DatasetWriter* w = new DatasetWriter(path, "{}");  // never closed: the process dies
    w->Append(MakeDemo(6, 0, false));
    w->Append(MakeDemo(8, 1, false));
    _exit(0);
  }
  int status = 0;
  waitpid(child, &status, 0);
  DatasetReader r(path);
  EXPECT_EQ(r.demo_names().size(), 2u);
  EXPECT_EQ(r.total_samples(), 14);
  EXPECT_EQ(r.Read("demo_1").num_samples(), 8);
  std::filesystem::remove(path);
}

std::string ReadError(const std::string& path) {
  try {
    DatasetReader r(path);
    for (const auto& n : r.demo_names()) r.Read(n);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Dataset, BadFilesGiveClearErrors) {
  EXPECT_NE(ReadError("/nonexistent/x.hdf5").find("does not exist"), std::string::npos);
  const std::string garbage = TempPath("garbage.hdf5");
  std::ofstream(garbage) << "this is not HDF5";
  EXPECT_NE(ReadError(garbage).find("is not an HDF5 file"), std::string::npos);
  // A file cut in half.
  const std::string path = TempPath("truncated.hdf5");
  {
    DatasetWriter w(path, "{}");
    for (int i = 0; i < 3; ++i) w.Append(MakeDemo(200, static_cast<uint64_t>(i), false));
  }
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  const std::string e = ReadError(path);
  EXPECT_FALSE(e.empty()) << "a truncated file must not read back silently";
  EXPECT_NE(e.find(path), std::string::npos) << e;
  // An HDF5 file without the layout.
  const std::string other = TempPath("other.hdf5");
  H5Fclose(H5Fcreate(other.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  EXPECT_NE(ReadError(other).find("not a robomimic-layout dataset"), std::string::npos);
  for (const auto& p : {garbage, path, other}) std::filesystem::remove(p);
}

// HDF5's Fletcher-32 checksum on every array: one flipped bit in the
// actions, which no shape or range check could see, fails the read.
TEST(Dataset, AFlippedBitInTheActionsFailsItsChecksum) {
  const std::string path = TempPath("flipped.hdf5");
  Demo d = MakeDemo(50, 0, false);
  d.actions.setConstant(0.123456789);  // a byte pattern to find in the file
  {
    DatasetWriter w(path, "{}");
    w.Append(d);
  }
  EXPECT_EQ(DatasetReader(path).Read("demo_0").actions, d.actions);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const double value = 0.123456789;
  const std::string pattern(reinterpret_cast<const char*>(&value), sizeof value);
  const size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos);
  bytes[at + 3] = static_cast<char>(bytes[at + 3] ^ 0x04);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  try {
    DatasetReader(path).Read("demo_0");
    ADD_FAILURE() << "a flipped bit read back silently";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("array 'actions' cannot be read (its checksum does not "
                                         "match"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

// Found by fuzz/dataset_fuzzer: an array header claiming 15 GB made the
// reader allocate it. Here a valid file's actions are replaced by a chunked
// array of 2^30 x 10 doubles with no chunk written: legal HDF5, 86 GB
// claimed in a file of a few kB.
TEST(Dataset, AnArrayClaimingMoreThanItsFileCanHoldIsRefusedBeforeAllocating) {
  const std::string path = TempPath("claims.hdf5");
  {
    DatasetWriter w(path, "{}");
    w.Append(MakeDemo(5, 0, false));
  }
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    ASSERT_GE(H5Ldelete(file, "data/demo_0/actions", H5P_DEFAULT), 0);
    const hsize_t dims[2] = {hsize_t(1) << 30, 10}, chunk[2] = {1024, 10};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 2, chunk);
    const hid_t set = H5Dcreate2(file, "data/demo_0/actions", H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                 dcpl, H5P_DEFAULT);
    ASSERT_GE(set, 0);
    H5Dclose(set);
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Fclose(file);
  }
  ASSERT_LT(std::filesystem::file_size(path), 1u << 20);
  try {
    DatasetReader(path).Read("demo_0");
    ADD_FAILURE() << "an 86 GB array was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("array 'actions' claims 1073741824 x 10"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("its header is corrupt"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

// A file fuzz/dataset_fuzzer made: the actions' element type claims 4 MB
// per number, and HDF5 1.10's H5Dread then copied 4 MB out of a 404-byte
// buffer (AddressSanitizer: heap-buffer-overflow in H5VM_memcpyvv). The
// header checks refuse it before HDF5 reads a byte of it.
TEST(Dataset, AFuzzedFileThatMadeHdf5OverreadIsRefusedFirst) {
  const std::string path =
      std::string(SAIL_TEST_DATA_DIR) + "/tests/data/fuzz/dataset_overread.hdf5";
  try {
    DatasetReader reader(path);
    for (const std::string& name : reader.demo_names()) reader.Read(name, true);
    ADD_FAILURE() << "read without complaint";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("array 'actions' holds no numbers of 1-16 bytes"),
              std::string::npos)
        << e.what();
  }
}

// Another file fuzz/dataset_fuzzer made: a corrupt attribute message that
// HDF5 1.10's H5Aexists reads past its buffer for (heap-buffer-overflow
// under AddressSanitizer), before any check of ours can look at it. The
// reader's child process meets it first: under the sanitizer that child
// dies and the error says so; without it HDF5 reads garbage and a later
// check refuses the file. Either way an error names the file.
TEST(Dataset, AFileThatCrashesHdf5ItselfIsAnErrorNamingIt) {
  const std::string path =
      std::string(SAIL_TEST_DATA_DIR) + "/tests/data/fuzz/dataset_attribute_overread.hdf5";
  try {
    DatasetReader reader(path);
    for (const std::string& name : reader.demo_names()) reader.Read(name, true);
    ADD_FAILURE() << "read without complaint";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dataset_attribute_overread.hdf5"), std::string::npos)
        << e.what();
  }
}

// env_args must be a JSON object; JSON of another kind (a number, a list)
// made `sail dataset info` end in nlohmann's own exception (fuzz/dataset_fuzzer).
TEST(Dataset, EnvArgsOfTheWrongKindAreNamedErrors) {
  const auto error_of = [](const std::string& env) {
    const std::string path = TempPath("env.hdf5");
    {
      DatasetWriter w(path, env);
      w.Append(MakeDemo(2, 0, false));
    }
    std::string message;
    try {
      DatasetReader(path).origin();
    } catch (const Error& e) {
      message = e.what();
    }
    std::filesystem::remove(path);
    return message;
  };
  EXPECT_NE(error_of("7").find("env_args is not a JSON object"), std::string::npos);
  EXPECT_NE(error_of("[1, 2]").find("env_args is not a JSON object"), std::string::npos);
  EXPECT_NE(error_of(R"({"env_name": 3})").find("env_args env_name is not a string"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"env_kwargs": 3})").find("env_kwargs is not a JSON object"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"env_name": "lift", "env_kwargs": {"world": "franka_table"}})"), "");
}

TEST(Dataset, NonFiniteValuesAreRefusedWhenWritten) {
  const std::string path = TempPath("nan.hdf5");
  DatasetWriter w(path, "{}");
  Demo d = MakeDemo(5, 0, false);
  d.obs["object"](3, 2) = std::numeric_limits<double>::quiet_NaN();
  try {
    w.Append(d);
    ADD_FAILURE() << "a NaN observation was written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("observation 'object' row 3 has a non-finite value"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(w.demos(), 0);
  w.Close();
  std::filesystem::remove(path);
}

TEST(Dataset, InconsistentDemosAreRefused) {
  const std::string path = TempPath("inconsistent.hdf5");
  DatasetWriter w(path, "{}");
  Demo d = MakeDemo(5, 0, false);
  d.obs["object"] = RowMatrix::Zero(4, 14);
  try {
    w.Append(d);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("observation 'object' has 4 rows, expected 5"),
              std::string::npos);
  }
  EXPECT_EQ(w.demos(), 0);
  w.Close();
  std::filesystem::remove(path);
}

void WriteDataset(const std::string& path, const std::string& env_args,
                  const std::vector<Demo>& demos) {
  DatasetWriter w(path, env_args);
  for (const Demo& d : demos) w.Append(d);
}

std::string MergeError(const std::vector<std::string>& inputs, const std::string& out) {
  try {
    MergeDatasets(inputs, out);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Dataset, MergedDatasetsHoldEveryDemoInOrderWithTheirImages) {
  const std::string a = TempPath("merge_a.hdf5"), b = TempPath("merge_b.hdf5"),
                    out = TempPath("merge_out.hdf5");
  // Two collections of one set-up, run from two checkouts.
  const auto env = [](const std::string& checkout) {
    return R"({"env_name": "lift", "env_kwargs": {"world": "franka_table", "world_file": ")" +
           checkout + R"(/lift.yaml"}})";
  };
  const std::string env_a = env("/a"), env_b = env("/b");
  const Demo d0 = MakeDemo(6, 0, true), d1 = MakeDemo(4, 1, true), d2 = MakeDemo(9, 150, true);
  WriteDataset(a, env_a, {d0, d1});
  WriteDataset(b, env_b, {d2});

  const MergeSummary m = MergeDatasets({a, b}, out);
  EXPECT_EQ(m.demos, 3);
  EXPECT_EQ(m.total_samples, 19);
  DatasetReader r(out);
  EXPECT_EQ(r.env_args_json(), env_a);
  ASSERT_EQ(r.demo_names().size(), 3u);
  const std::vector<const Demo*> expected = {&d0, &d1, &d2};
  for (size_t k = 0; k < 3; ++k) {
    const Demo got = r.Read(r.demo_names()[k], true);
    EXPECT_EQ(got.seed, expected[k]->seed);
    EXPECT_EQ(got.success, expected[k]->success);
    EXPECT_EQ(got.actions, expected[k]->actions);
    EXPECT_EQ(got.obs.at("object"), expected[k]->obs.at("object"));
    EXPECT_EQ(got.images.at("front").rgb, expected[k]->images.at("front").rgb);
  }
  for (const auto& p : {a, b, out}) std::filesystem::remove(p);
}

TEST(Dataset, MergingRefusesDatasetsThatDisagreeAndWritesNothing) {
  const std::string a = TempPath("mr_a.hdf5"), b = TempPath("mr_b.hdf5"),
                    out = TempPath("mr_out.hdf5");
  const std::string env = R"({"env_name": "lift", "env_kwargs": {"cameras": []}})";
  WriteDataset(a, env, {MakeDemo(5, 0, false), MakeDemo(5, 1, false)});

  // The same seed twice.
  WriteDataset(b, env, {MakeDemo(5, 1, false)});
  std::string e = MergeError({a, b}, out);
  EXPECT_NE(e.find("seed 1 is demo_1 of '" + a + "' and demo_0 of '" + b + "'"), std::string::npos)
      << e;
  EXPECT_FALSE(std::filesystem::exists(out));
  std::filesystem::remove(b);

  // Another task, or other cameras.
  WriteDataset(b, R"({"env_name": "stack", "env_kwargs": {"cameras": []}})",
               {MakeDemo(5, 7, false)});
  e = MergeError({a, b}, out);
  EXPECT_NE(e.find("env_args differ in env_name"), std::string::npos) << e;
  std::filesystem::remove(b);
  WriteDataset(b, R"({"env_name": "lift", "env_kwargs": {"cameras": ["front"]}})",
               {MakeDemo(5, 7, false)});
  e = MergeError({a, b}, out);
  EXPECT_NE(e.find("env_args differ in env_kwargs.cameras"), std::string::npos) << e;
  std::filesystem::remove(b);

  // A file labelled (obs/critical) beside one that is not.
  Demo labelled = MakeDemo(5, 7, false);
  labelled.obs["critical"] = RowMatrix::Zero(5, 1);
  WriteDataset(b, env, {labelled});
  e = MergeError({a, b}, out);
  EXPECT_NE(e.find("demo_0 of '" + b + "' has observations [critical, object, robot0_eef_pos], " +
                   "demo_0 of '" + a + "' [object, robot0_eef_pos]"),
            std::string::npos)
      << e;
  EXPECT_FALSE(std::filesystem::exists(out));
  std::filesystem::remove(b);

  // The same keys, one of them wider (a world with another object).
  Demo wider = MakeDemo(5, 7, false);
  wider.obs["object"] = RowMatrix::Random(5, 21);
  WriteDataset(b, env, {wider});
  e = MergeError({a, b}, out);
  EXPECT_NE(e.find("demo_0 of '" + b + "' has 21 values a sample in obs/object, demo_0 of '" + a +
                   "' 14"),
            std::string::npos)
      << e;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(out + ".merging"));
  std::filesystem::remove(b);

  // Frames of another size (checked as they are copied).
  const std::string c = TempPath("mr_c.hdf5"), d = TempPath("mr_d.hdf5");
  WriteDataset(c, env, {MakeDemo(5, 0, true)});
  Demo larger = MakeDemo(5, 1, true);
  larger.images["front"].width_px = 12;
  larger.images["front"].height_px = 2;  // as many pixels, another shape
  WriteDataset(d, env, {larger});
  e = MergeError({c, d}, out);
  EXPECT_NE(
      e.find("demo_0 of '" + d + "' has front frames of 12x2 px, demo_0 of '" + c + "' 6x4 px"),
      std::string::npos)
      << e;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(out + ".merging"));
  WriteDataset(b, env, {MakeDemo(5, 7, false)});

  // One input, an output that exists (an input among them).
  EXPECT_NE(MergeError({a}, out).find("at least two"), std::string::npos);
  EXPECT_NE(MergeError({a, b}, a).find("already exists"), std::string::npos);
  EXPECT_TRUE(DatasetReader(a).demo_names().size() == 2u) << "an input is never touched";
  for (const auto& p : {a, b, c, d}) std::filesystem::remove(p);
}

}  // namespace
}  // namespace sail::dataset
