// Demonstration datasets in the robomimic HDF5 layout:
//
//   data/                      attrs: total (samples over all demos), env_args (JSON)
//   data/demo_<k>/             attrs: num_samples, seed, success (0/1), operator_speed
//   data/demo_<k>/actions            (N, A) float64   commanded actions
//   data/demo_<k>/actions_reached    (N, A) float64   reached-pose actions
//   data/demo_<k>/timestamps_s       (N)    float64
//   data/demo_<k>/obs/<key>          (N, d) float64   low-dimensional observations
//   data/demo_<k>/obs/<camera>_image (N, H, W, 3) uint8
//
// Every demo is written and flushed as a whole, and data.attrs["total"]
// updated with it, so a file whose writer was interrupted between demos is
// complete up to its last demo. No simulator or policy code in here.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sail::dataset {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// N frames of H x W RGB8, frame-major.
struct ImageStack {
  int height_px = 0, width_px = 0;
  std::vector<uint8_t> rgb;
  int frames() const {
    return height_px * width_px == 0 ? 0
                                     : static_cast<int>(rgb.size()) / (height_px * width_px * 3);
  }
};

struct Demo {
  uint64_t seed = 0;
  bool success = false;
  double operator_speed = 1.0;  // the scripted operator's speed scale (1: nominal)
  std::vector<double> timestamps_s;
  std::map<std::string, RowMatrix> obs;      // key -> (N, d)
  std::map<std::string, ImageStack> images;  // camera -> frames (obs/<camera>_image)
  RowMatrix actions, actions_reached;        // (N, A)
  int num_samples() const { return static_cast<int>(timestamps_s.size()); }
  // Throws sail::Error when arrays disagree on N or actions on A.
  void Validate() const;
};

class DatasetWriter {
 public:
  // Creates `path` (replacing a file there); env_args is stored as the JSON
  // text robomimic reads (task, world, action layout, rates, ...). Throws
  // sail::Error when the file cannot be created.
  DatasetWriter(const std::string& path, const std::string& env_args_json);
  ~DatasetWriter();  // closes the file (errors are logged, not thrown)
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  // Writes the demo as data/demo_<demos()> and flushes it to disk.
  void Append(const Demo& demo);
  void Close();
  int demos() const { return demos_; }
  long long total_samples() const { return total_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int demos_ = 0;
  long long total_ = 0;
  std::string path_;
};

class DatasetReader {
 public:
  // Opens `path` read-only. Throws sail::Error saying what is wrong for a
  // missing, non-HDF5 or truncated file, or one without the layout above.
  // The file is first read in a child process (every demo's low-dimensional
  // arrays): a corrupt file that crashes HDF5 itself is an error here.
  explicit DatasetReader(const std::string& path);
  ~DatasetReader();
  DatasetReader(const DatasetReader&) = delete;
  DatasetReader& operator=(const DatasetReader&) = delete;

  const std::string& env_args_json() const { return env_args_; }
  // What env_args says of the demos' origin: robomimic's env_name and
  // env_kwargs.world ("" where it says nothing). Throws sail::Error naming
  // the dataset when env_args is not a JSON object or those fields are not
  // strings.
  // What env_args says the demos came from: the task, the world's name and
  // the world file they were collected in (empty when not recorded).
  struct Origin {
    std::string task, world, world_file;
  };
  Origin origin() const;
  long long total_samples() const { return total_; }
  // demo_0, demo_1, ... in index order.
  const std::vector<std::string>& demo_names() const { return names_; }
  // Reads one demo (images only when `with_images`). Throws sail::Error
  // naming the demo and dataset for missing or inconsistent arrays.
  Demo Read(const std::string& name, bool with_images = false) const;
  // Observation keys (low-dimensional and image) of one demo.
  std::vector<std::string> ObsKeys(const std::string& name) const;

 private:
  DatasetReader(const std::string& path, bool read_in_child_first);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_, env_args_;
  long long total_ = 0;
  std::vector<std::string> names_;
};

// What MergeDatasets wrote.
struct MergeSummary {
  int demos = 0;
  long long total_samples = 0;
};

// Writes the demos of `inputs`, in order (each file's demos in index order),
// to the new dataset `out`, with the first input's env_args. The inputs must
// come from the same collection set-up: env_args equal but for
// env_kwargs.world_file (the same world file read from two checkouts), and
// in every demo the same observation keys, widths, camera frame sizes and
// action width as the first; and no seed may appear twice (a demo counted
// twice would weigh double in training). Throws sail::Error naming the file,
// demo and field that disagree: before anything is written, except for a
// frame size, which is checked as the frames are copied (each is read
// once). `out` must not exist; the merge is written to `out`.merging and
// renamed when complete, so an interrupted or refused merge leaves nothing
// under `out`. Inputs are only read.
MergeSummary MergeDatasets(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace sail::dataset
