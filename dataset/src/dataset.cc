#include "sail/dataset/dataset.h"

#include <hdf5.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <optional>
#include <set>

#include <nlohmann/json.hpp>

#include "sail/common/check.h"
#include "sail/common/child_process.h"

namespace sail::dataset {
namespace {

// HDF5 prints its own error stack by default; errors here are exceptions.
void SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// An owned HDF5 identifier, closed with the function it was opened for.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    Reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
    return *this;
  }
  ~Handle() { Reset(); }
  void Reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

Handle Group(hid_t parent, const std::string& name, bool create) {
  const hid_t id = create ? H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)
                          : H5Gopen2(parent, name.c_str(), H5P_DEFAULT);
  return Handle(id, H5Gclose);
}

bool Exists(hid_t parent, const std::string& name) {
  return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0;
}

// ------------------------------------------------------------ writing

// Every non-empty array is chunked and carries HDF5's Fletcher-32 checksum
// filter, which H5Dread verifies: a zeroed block or flipped bit fails the
// read instead of reaching training. Chunks hold whole rows, about 1 MiB.
Handle ChecksummedLayout(const std::vector<hsize_t>& dims, hid_t type) {
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  SAIL_THROW_UNLESS(dcpl.ok(), "dataset: cannot create an array property list");
  if (std::find(dims.begin(), dims.end(), hsize_t{0}) != dims.end()) return dcpl;
  hsize_t row_bytes = H5Tget_size(type);
  for (size_t i = 1; i < dims.size(); ++i) row_bytes *= dims[i];
  std::vector<hsize_t> chunk = dims;
  chunk[0] = std::clamp<hsize_t>((hsize_t{1} << 20) / std::max<hsize_t>(row_bytes, 1), 1, dims[0]);
  SAIL_THROW_UNLESS(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) >= 0 &&
                        H5Pset_fletcher32(dcpl.get()) >= 0,
                    "dataset: cannot set the checksum filter");
  return dcpl;
}

void WriteArray(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims, hid_t type,
                const void* data) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  const Handle layout = ChecksummedLayout(dims, type);
  Handle set(
      H5Dcreate2(parent, name.c_str(), type, space.get(), H5P_DEFAULT, layout.get(), H5P_DEFAULT),
      H5Dclose);
  SAIL_THROW_UNLESS(set.ok(), "dataset: cannot create array '" << name << "'");
  SAIL_THROW_UNLESS(H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0,
                    "dataset: cannot write array '" << name << "'");
}

void WriteMatrix(hid_t parent, const std::string& name, const RowMatrix& m) {
  WriteArray(parent, name, {static_cast<hsize_t>(m.rows()), static_cast<hsize_t>(m.cols())},
             H5T_NATIVE_DOUBLE, m.data());
}

template <typename T>
void SetAttribute(hid_t object, const std::string& name, hid_t type, const T& value) {
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(object, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose);
  SAIL_THROW_UNLESS(attr.ok() && H5Awrite(attr.get(), type, &value) >= 0,
                    "dataset: cannot write attribute '" << name << "'");
}

void SetStringAttribute(hid_t object, const std::string& name, const std::string& value) {
  if (H5Aexists(object, name.c_str()) > 0) H5Adelete(object, name.c_str());
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<size_t>(1, value.size()));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose);
  SAIL_THROW_UNLESS(attr.ok() && H5Awrite(attr.get(), type.get(), value.data()) >= 0,
                    "dataset: cannot write attribute '" << name << "'");
}

// ------------------------------------------------------------ reading

template <typename T>
T GetAttribute(hid_t object, const std::string& name, hid_t type, const std::string& where) {
  SAIL_THROW_UNLESS(H5Aexists(object, name.c_str()) > 0,
                    where << ": attribute '" << name << "' is missing");
  Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
  T value{};
  SAIL_THROW_UNLESS(attr.ok() && H5Aread(attr.get(), type, &value) >= 0,
                    where << ": attribute '" << name << "' cannot be read");
  return value;
}

std::string GetStringAttribute(hid_t object, const std::string& name, const std::string& where) {
  SAIL_THROW_UNLESS(H5Aexists(object, name.c_str()) > 0,
                    where << ": attribute '" << name << "' is missing");
  Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  SAIL_THROW_UNLESS(H5Tget_class(type.get()) == H5T_STRING,
                    where << ": attribute '" << name << "' is not a string");
  if (H5Tis_variable_str(type.get()) > 0) {
    char* text = nullptr;
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    SAIL_THROW_UNLESS(H5Aread(attr.get(), mem.get(), &text) >= 0,
                      where << ": attribute '" << name << "' cannot be read");
    std::string out = text ? text : "";
    H5free_memory(text);
    return out;
  }
  std::string out(H5Tget_size(type.get()), '\0');
  SAIL_THROW_UNLESS(H5Aread(attr.get(), type.get(), out.data()) >= 0,
                    where << ": attribute '" << name << "' cannot be read");
  out.erase(std::find(out.begin(), out.end(), '\0'), out.end());
  return out;
}

std::vector<hsize_t> Dims(hid_t set) {
  Handle space(H5Dget_space(set), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

// Checks, before anything is allocated or read, that the array's header is
// one a reader can trust HDF5 with:
// - its element type is of `type_class` (numbers as numbers: no strings or
//   compounds to convert; images are bytes);
// - it claims no more than 1024x its file's size plus 1 MiB (our writer
//   stores arrays uncompressed, and compressed robomimic files shrink by far
//   less than 1000x);
// - stored compact or contiguous (never compressed), it holds every byte it
//   claims. HDF5 1.10 reads past its own buffer for a compact array whose
//   shape claims more than it stores (found by fuzz/dataset_fuzzer).
enum class Elements { kNumbers, kBytes };  // floats or integers; uint8 (images)

void CheckArrayHeader(hid_t set, const std::vector<hsize_t>& dims, Elements elements,
                      const std::string& where, const std::string& name) {
  Handle type(H5Dget_type(set), H5Tclose);
  const H5T_class_t type_class = type.ok() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
  const size_t element_bytes = type.ok() ? H5Tget_size(type.get()) : 0;
  const bool fits = elements == Elements::kNumbers
                        ? (type_class == H5T_FLOAT || type_class == H5T_INTEGER) &&
                              element_bytes >= 1 && element_bytes <= 16
                        : type_class == H5T_INTEGER && element_bytes == 1;
  SAIL_THROW_UNLESS(
      fits, where << ": array '" << name << "' holds "
                  << (elements == Elements::kNumbers ? "no numbers of 1-16 bytes" : "no bytes")
                  << ": the file is not a dataset of this layout, or corrupt");
  Handle file(H5Iget_file_id(set), H5Fclose);
  hsize_t file_bytes = 0;
  SAIL_THROW_UNLESS(
      file.ok() && H5Fget_filesize(file.get(), &file_bytes) >= 0,
      where << ": the size of the file holding array '" << name << "' cannot be read");
  double bytes = static_cast<double>(element_bytes);
  std::string shape;
  for (hsize_t d : dims) {
    bytes *= static_cast<double>(d);
    shape += (shape.empty() ? "" : " x ") + std::to_string(d);
  }
  const double limit = 1024.0 * static_cast<double>(file_bytes) + double(1 << 20);
  SAIL_THROW_UNLESS(bytes <= limit, where << ": array '" << name << "' claims " << shape << " ("
                                          << bytes / 1e9 << " GB), more than a file of "
                                          << file_bytes
                                          << " bytes can hold: its header is corrupt");
  Handle plist(H5Dget_create_plist(set), H5Pclose);
  const H5D_layout_t layout = plist.ok() ? H5Pget_layout(plist.get()) : H5D_LAYOUT_ERROR;
  SAIL_THROW_UNLESS(layout == H5D_COMPACT || layout == H5D_CONTIGUOUS || layout == H5D_CHUNKED,
                    where << ": array '" << name
                          << "' has a storage layout this reader does not "
                             "take (virtual or unreadable)");
  if (layout != H5D_CHUNKED && bytes > 0) {
    const hsize_t stored = H5Dget_storage_size(set);
    SAIL_THROW_UNLESS(static_cast<double>(stored) == bytes,
                      where << ": array '" << name << "' claims " << shape << " ("
                            << static_cast<size_t>(bytes) << " bytes) but stores " << stored
                            << ": its header is corrupt or the file truncated");
  }
}

Handle OpenArray(hid_t parent, const std::string& name, const std::string& where) {
  SAIL_THROW_UNLESS(Exists(parent, name), where << ": array '" << name << "' is missing");
  Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  SAIL_THROW_UNLESS(set.ok(), where << ": array '" << name << "' cannot be opened");
  return set;
}

// A 1-D or 2-D float array as an (N, d) matrix.
RowMatrix ReadMatrix(hid_t parent, const std::string& name, const std::string& where) {
  Handle set = OpenArray(parent, name, where);
  const std::vector<hsize_t> dims = Dims(set.get());
  SAIL_THROW_UNLESS(dims.size() == 1 || dims.size() == 2, where << ": array '" << name
                                                                << "' has rank " << dims.size()
                                                                << ", expected 1 or 2");
  CheckArrayHeader(set.get(), dims, Elements::kNumbers, where, name);
  RowMatrix m(static_cast<Eigen::Index>(dims[0]),
              dims.size() == 2 ? static_cast<Eigen::Index>(dims[1]) : 1);
  SAIL_THROW_UNLESS(
      m.size() == 0 ||
          H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data()) >= 0,
      where << ": array '" << name
            << "' cannot be read (its checksum does not match, or the file is truncated or "
               "corrupt)");
  return m;
}

ImageStack ReadImages(hid_t parent, const std::string& name, const std::string& where) {
  Handle set = OpenArray(parent, name, where);
  const std::vector<hsize_t> dims = Dims(set.get());
  SAIL_THROW_UNLESS(dims.size() == 4 && dims[3] == 3,
                    where << ": image array '" << name << "' must be (N, H, W, 3)");
  CheckArrayHeader(set.get(), dims, Elements::kBytes, where, name);
  SAIL_THROW_UNLESS(dims[1] <= 65536 && dims[2] <= 65536,
                    where << ": image array '" << name << "' has " << dims[2] << " x " << dims[1]
                          << " pixel frames; at most 65536 on a side");
  ImageStack s;
  s.height_px = static_cast<int>(dims[1]);
  s.width_px = static_cast<int>(dims[2]);
  s.rgb.resize(dims[0] * dims[1] * dims[2] * 3);
  SAIL_THROW_UNLESS(s.rgb.empty() || H5Dread(set.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL,
                                             H5P_DEFAULT, s.rgb.data()) >= 0,
                    where << ": image array '" << name
                          << "' cannot be read (its checksum does not match, or the file is "
                             "truncated or corrupt)");
  return s;
}

std::vector<std::string> Children(hid_t group) {
  std::vector<std::string> names;
  H5Literate(
      group, H5_INDEX_NAME, H5_ITER_NATIVE, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

const std::string kImageSuffix = "_image";

bool IsImageKey(const std::string& key) {
  return key.size() > kImageSuffix.size() &&
         key.compare(key.size() - kImageSuffix.size(), kImageSuffix.size(), kImageSuffix) == 0;
}

}  // namespace

void Demo::Validate() const {
  const Eigen::Index n = num_samples();
  SAIL_THROW_UNLESS(n > 0, "demo has no samples");
  SAIL_THROW_UNLESS(actions.rows() == n && actions_reached.rows() == n,
                    "demo: " << n << " timestamps but " << actions.rows() << " actions and "
                             << actions_reached.rows() << " reached actions");
  SAIL_THROW_UNLESS(actions.cols() == actions_reached.cols() && actions.cols() > 0,
                    "demo: actions have " << actions.cols() << " columns, reached actions "
                                          << actions_reached.cols());
  for (const auto& [key, m] : obs)
    SAIL_THROW_UNLESS(m.rows() == n, "demo: observation '" << key << "' has " << m.rows()
                                                           << " rows, expected " << n);
  // Non-finite values would reach the normalisers and every gradient.
  const auto finite = [](const char* what, const std::string& key, const RowMatrix& m) {
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      SAIL_THROW_UNLESS(m.row(r).allFinite(),
                        "demo: " << what << key << " row " << r << " has a non-finite value");
  };
  for (size_t i = 0; i < timestamps_s.size(); ++i)
    SAIL_THROW_UNLESS(std::isfinite(timestamps_s[i]),
                      "demo: timestamps_s row " << i << " is not finite");
  finite("actions", "", actions);
  finite("actions_reached", "", actions_reached);
  for (const auto& [key, m] : obs) finite("observation ", "'" + key + "'", m);
  for (const auto& [camera, s] : images)
    SAIL_THROW_UNLESS(s.frames() == n, "demo: camera '" << camera << "' has " << s.frames()
                                                        << " frames, expected " << n);
}

// ------------------------------------------------------------ writer

struct DatasetWriter::Impl {
  Handle file, data;
};

DatasetWriter::DatasetWriter(const std::string& path, const std::string& env_args_json)
    : impl_(std::make_unique<Impl>()), path_(path) {
  SilenceHdf5();
  impl_->file = Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  SAIL_THROW_UNLESS(impl_->file.ok(), "dataset '" << path << "' cannot be created");
  impl_->data = Group(impl_->file.get(), "data", true);
  SetStringAttribute(impl_->data.get(), "env_args", env_args_json);
  SetAttribute<long long>(impl_->data.get(), "total", H5T_NATIVE_LLONG, 0);
  H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL);
}

DatasetWriter::~DatasetWriter() {
  try {
    Close();
  } catch (const std::exception& e) {
    spdlog::error("dataset '{}': {}", path_, e.what());
  }
}

void DatasetWriter::Append(const Demo& demo) {
  SAIL_THROW_UNLESS(impl_->file.ok(), "dataset '" << path_ << "' is closed");
  demo.Validate();
  const std::string name = "demo_" + std::to_string(demos_);
  Handle g = Group(impl_->data.get(), name, true);
  SAIL_THROW_UNLESS(g.ok(), "dataset '" << path_ << "': cannot create group " << name);
  const hsize_t n = static_cast<hsize_t>(demo.num_samples());
  SetAttribute<long long>(g.get(), "num_samples", H5T_NATIVE_LLONG, static_cast<long long>(n));
  SetAttribute<unsigned long long>(g.get(), "seed", H5T_NATIVE_ULLONG, demo.seed);
  SetAttribute<int>(g.get(), "success", H5T_NATIVE_INT, demo.success ? 1 : 0);
  SetAttribute<double>(g.get(), "operator_speed", H5T_NATIVE_DOUBLE, demo.operator_speed);
  WriteMatrix(g.get(), "actions", demo.actions);
  WriteMatrix(g.get(), "actions_reached", demo.actions_reached);
  WriteArray(g.get(), "timestamps_s", {n}, H5T_NATIVE_DOUBLE, demo.timestamps_s.data());
  Handle obs = Group(g.get(), "obs", true);
  for (const auto& [key, m] : demo.obs) WriteMatrix(obs.get(), key, m);
  for (const auto& [camera, s] : demo.images)
    WriteArray(obs.get(), camera + kImageSuffix,
               {n, static_cast<hsize_t>(s.height_px), static_cast<hsize_t>(s.width_px), 3},
               H5T_NATIVE_UINT8, s.rgb.data());
  ++demos_;
  total_ += static_cast<long long>(n);
  SetAttribute<long long>(impl_->data.get(), "total", H5T_NATIVE_LLONG, total_);
  // On disk before the next demo starts: an interruption loses at most that one.
  SAIL_THROW_UNLESS(H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL) >= 0,
                    "dataset '" << path_ << "': flush failed (disk full?)");
}

void DatasetWriter::Close() {
  if (!impl_->file.ok()) return;
  impl_->data.Reset();
  const herr_t status = H5Fclose(impl_->file.get());
  impl_->file = Handle();
  SAIL_THROW_UNLESS(status >= 0, "dataset '" << path_ << "': closing failed");
}

// ------------------------------------------------------------ reader

struct DatasetReader::Impl {
  Handle file, data;
};

DatasetReader::DatasetReader(const std::string& path) : DatasetReader(path, true) {}

DatasetReader::DatasetReader(const std::string& path, bool read_in_child_first)
    : impl_(std::make_unique<Impl>()), path_(path) {
  SilenceHdf5();
  SAIL_THROW_UNLESS(std::filesystem::exists(path), "dataset '" << path << "' does not exist");
  if (read_in_child_first) {
    // HDF5 1.10's object-header parsers have memory-safety bugs on corrupt
    // files (fuzz/dataset_fuzzer: a heap over-read inside H5Aexists), which
    // no check of ours can run before. A forked child first reads what the
    // callers will (every demo's layout and low-dimensional arrays); a crash
    // there is an error naming the file. Images are read once, here.
    ReadInChildFirst(
        [&path] {
          DatasetReader probe(path, false);
          for (const std::string& name : probe.demo_names()) {
            probe.ObsKeys(name);
            probe.Read(name, false);
          }
        },
        "dataset '" + path + "'", "HDF5's reader", "the file is corrupt", 600.0);
  }
  SAIL_THROW_UNLESS(H5Fis_hdf5(path.c_str()) > 0,
                    "dataset '" << path << "' is not an HDF5 file (or is truncated)");
  impl_->file = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  SAIL_THROW_UNLESS(impl_->file.ok(),
                    "dataset '" << path << "' cannot be opened: truncated or corrupt HDF5 file");
  SAIL_THROW_UNLESS(Exists(impl_->file.get(), "data"),
                    "dataset '" << path << "' has no 'data' group: not a robomimic-layout dataset");
  impl_->data = Group(impl_->file.get(), "data", false);
  const std::string where = "dataset '" + path + "'";
  env_args_ = GetStringAttribute(impl_->data.get(), "env_args", where + " data");
  total_ = GetAttribute<long long>(impl_->data.get(), "total", H5T_NATIVE_LLONG, where + " data");
  std::vector<std::pair<int, std::string>> indexed;
  for (const auto& name : Children(impl_->data.get())) {
    if (name.rfind("demo_", 0) != 0) continue;
    try {
      indexed.emplace_back(std::stoi(name.substr(5)), name);
    } catch (const std::exception&) {
      SAIL_THROW(where << ": group '" << name << "' is not demo_<number>");
    }
  }
  std::sort(indexed.begin(), indexed.end());
  for (auto& [index, name] : indexed) names_.push_back(name);
  long long sum = 0;
  for (const auto& name : names_) {
    Handle g = Group(impl_->data.get(), name, false);
    sum += GetAttribute<long long>(g.get(), "num_samples", H5T_NATIVE_LLONG, where + " " + name);
  }
  SAIL_THROW_UNLESS(sum == total_, where << ": data.attrs['total'] is " << total_
                                         << " but the demos hold " << sum << " samples");
}

DatasetReader::~DatasetReader() = default;

std::vector<std::string> DatasetReader::ObsKeys(const std::string& name) const {
  SAIL_THROW_UNLESS(Exists(impl_->data.get(), name),
                    "dataset '" << path_ << "' has no demo '" << name << "'");
  Handle g = Group(impl_->data.get(), name, false);
  SAIL_THROW_UNLESS(Exists(g.get(), "obs"),
                    "dataset '" << path_ << "' " << name << ": no 'obs' group");
  Handle obs = Group(g.get(), "obs", false);
  return Children(obs.get());
}

Demo DatasetReader::Read(const std::string& name, bool with_images) const {
  const std::string where = "dataset '" + path_ + "' " + name;
  SAIL_THROW_UNLESS(Exists(impl_->data.get(), name),
                    "dataset '" << path_ << "' has no demo '" << name << "'");
  Handle g = Group(impl_->data.get(), name, false);
  Demo d;
  d.seed = GetAttribute<unsigned long long>(g.get(), "seed", H5T_NATIVE_ULLONG, where);
  d.success = GetAttribute<int>(g.get(), "success", H5T_NATIVE_INT, where) != 0;
  d.operator_speed = GetAttribute<double>(g.get(), "operator_speed", H5T_NATIVE_DOUBLE, where);
  const long long n = GetAttribute<long long>(g.get(), "num_samples", H5T_NATIVE_LLONG, where);
  d.actions = ReadMatrix(g.get(), "actions", where);
  d.actions_reached = ReadMatrix(g.get(), "actions_reached", where);
  const RowMatrix t = ReadMatrix(g.get(), "timestamps_s", where);
  d.timestamps_s.assign(t.data(), t.data() + t.size());
  Handle obs = Group(g.get(), "obs", false);
  SAIL_THROW_UNLESS(obs.ok(), where << ": no 'obs' group");
  for (const auto& key : Children(obs.get())) {
    if (IsImageKey(key)) {
      if (with_images)
        d.images[key.substr(0, key.size() - kImageSuffix.size())] =
            ReadImages(obs.get(), key, where);
    } else {
      d.obs[key] = ReadMatrix(obs.get(), key, where);
    }
  }
  SAIL_THROW_UNLESS(d.num_samples() == n, where << ": num_samples is " << n << " but "
                                                << d.num_samples() << " timestamps are stored");
  try {
    d.Validate();
  } catch (const Error& e) {
    SAIL_THROW(where << ": " << e.what());
  }
  return d;
}

DatasetReader::Origin DatasetReader::origin() const {
  const nlohmann::json env = nlohmann::json::parse(env_args_, nullptr, false);
  SAIL_THROW_UNLESS(!env.is_discarded() && env.is_object(),
                    "dataset '" << path_ << "': env_args is not a JSON object");
  Origin o;
  const auto text = [&](const nlohmann::json& j, const char* key, const std::string& field) {
    if (!j.contains(key)) return std::string();
    SAIL_THROW_UNLESS(j[key].is_string(),
                      "dataset '" << path_ << "': env_args " << field << " is not a string");
    return j[key].get<std::string>();
  };
  o.task = text(env, "env_name", "env_name");
  if (env.contains("env_kwargs")) {
    SAIL_THROW_UNLESS(env["env_kwargs"].is_object(),
                      "dataset '" << path_ << "': env_args env_kwargs is not a JSON object");
    o.world = text(env["env_kwargs"], "world", "env_kwargs.world");
    o.world_file = text(env["env_kwargs"], "world_file", "env_kwargs.world_file");
  }
  return o;
}

// ------------------------------------------------------------ merge

namespace {

// env_args without what may differ between two collections of one set-up.
nlohmann::json ComparableEnvArgs(const DatasetReader& r, const std::string& path) {
  nlohmann::json env = nlohmann::json::parse(r.env_args_json(), nullptr, false);
  SAIL_THROW_UNLESS(!env.is_discarded() && env.is_object(),
                    "merge: dataset '" << path << "': env_args is not a JSON object");
  if (env.contains("env_kwargs") && env["env_kwargs"].is_object())
    env["env_kwargs"].erase("world_file");
  return env;
}

// The first field where a and b differ ("env_kwargs.cameras"), "" if none.
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b,
                            const std::string& prefix) {
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (auto it = a.begin(); it != a.end(); ++it) keys.insert(it.key());
    for (auto it = b.begin(); it != b.end(); ++it) keys.insert(it.key());
    for (const std::string& k : keys) {
      const std::string field = prefix.empty() ? k : prefix + "." + k;
      if (!a.contains(k) || !b.contains(k)) return field;
      const std::string d = FirstDifference(a[k], b[k], field);
      if (!d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : (prefix.empty() ? "env_args" : prefix);
}

std::string Keys(const std::vector<std::string>& keys) {
  std::string s;
  for (const std::string& k : keys) s += (s.empty() ? "" : ", ") + k;
  return "[" + s + "]";
}

}  // namespace

MergeSummary MergeDatasets(const std::vector<std::string>& inputs, const std::string& out) {
  SAIL_THROW_UNLESS(inputs.size() >= 2, "merge: give at least two datasets to merge");
  SAIL_THROW_UNLESS(!std::filesystem::exists(out),
                    "merge: '" << out << "' already exists; a dataset is never overwritten");
  std::vector<std::unique_ptr<DatasetReader>> readers;
  for (const std::string& in : inputs) readers.push_back(std::make_unique<DatasetReader>(in));

  // Check everything the low-dimensional arrays show before writing: every
  // demo as the first one, every seed once. Frames are read once, to be
  // written; their sizes are checked then.
  const nlohmann::json env0 = ComparableEnvArgs(*readers[0], inputs[0]);
  struct Layout {
    std::vector<std::string> keys;               // sorted
    std::map<std::string, Eigen::Index> widths;  // low-dimensional key -> columns
    Eigen::Index action_width = 0;
  };
  std::optional<Layout> first;
  std::string first_where;
  std::map<uint64_t, std::string> seen;  // seed -> "demo_k of 'file'"
  for (size_t f = 0; f < readers.size(); ++f) {
    const DatasetReader& r = *readers[f];
    const std::string diff = FirstDifference(env0, ComparableEnvArgs(r, inputs[f]), "");
    SAIL_THROW_UNLESS(diff.empty(), "merge: '" << inputs[f] << "' and '" << inputs[0]
                                               << "' were not collected alike: env_args differ in "
                                               << diff << "; merge only collections of one task, "
                                               << "world and recording settings");
    for (const std::string& name : r.demo_names()) {
      const std::string where = name + " of '" + inputs[f] + "'";
      Layout layout;
      layout.keys = r.ObsKeys(name);
      std::sort(layout.keys.begin(), layout.keys.end());
      const Demo d = r.Read(name, false);
      for (const auto& [key, m] : d.obs) layout.widths[key] = m.cols();
      layout.action_width = d.actions.cols();
      if (!first) {
        first = layout;
        first_where = where;
      }
      SAIL_THROW_UNLESS(layout.keys == first->keys,
                        "merge: " << where << " has observations " << Keys(layout.keys) << ", "
                                  << first_where << " " << Keys(first->keys)
                                  << " (label the merged file instead: merge the unlabelled "
                                     "collections, then run sail label on the result)");
      for (const auto& [key, width] : layout.widths)
        SAIL_THROW_UNLESS(width == first->widths.at(key),
                          "merge: " << where << " has " << width << " values a sample in obs/"
                                    << key << ", " << first_where << " " << first->widths.at(key)
                                    << " (collected in another version of the world)");
      SAIL_THROW_UNLESS(layout.action_width == first->action_width,
                        "merge: " << where << " has " << layout.action_width
                                  << " action values a sample, " << first_where << " "
                                  << first->action_width << " (another robot or arm count)");
      const auto [it, fresh] = seen.emplace(d.seed, where);
      SAIL_THROW_UNLESS(fresh, "merge: seed " << d.seed << " is " << it->second << " and " << where
                                              << "; collections to merge need disjoint seeds "
                                                 "(sail collect --seed at least the other's "
                                                 "first seed plus its --max-attempts)");
    }
  }

  // Written next to the destination, then renamed: an interrupted merge, or
  // one refused for a frame size, leaves nothing under the name asked for.
  const std::string tmp = out + ".merging";
  MergeSummary summary;
  try {
    DatasetWriter w(tmp, readers[0]->env_args_json());
    std::map<std::string, std::array<int, 2>>
        frame_px;  // camera -> width, height in the first demo
    for (size_t f = 0; f < readers.size(); ++f)
      for (const std::string& name : readers[f]->demo_names()) {
        const Demo d = readers[f]->Read(name, true);
        for (const auto& [camera, stack] : d.images) {
          const std::array<int, 2> px = {stack.width_px, stack.height_px};
          const auto [it, fresh] = frame_px.emplace(camera, px);
          SAIL_THROW_UNLESS(fresh || it->second == px,
                            "merge: " << name << " of '" << inputs[f] << "' has " << camera
                                      << " frames of " << px[0] << "x" << px[1] << " px, "
                                      << first_where << " " << it->second[0] << "x" << it->second[1]
                                      << " px");
        }
        w.Append(d);
      }
    w.Close();
    summary.demos = w.demos();
    summary.total_samples = w.total_samples();
    std::filesystem::rename(tmp, out);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  return summary;
}

}  // namespace sail::dataset
