// Demonstration datasets (HDF5, robomimic layout): open, list, read every
// demo with its images, as `sail dataset info` and `sail train` do.
#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/dataset/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sail;
  const std::string path = fuzz::ScratchDir() + "/demos.hdf5";
  fuzz::WriteFile(path, data, size);
  try {
    dataset::DatasetReader reader(path);
    for (const std::string& name : reader.demo_names()) {
      reader.ObsKeys(name);
      const dataset::Demo demo = reader.Read(name, true);
      demo.Validate();
      SAIL_FUZZ_ASSERT(demo.actions.rows() == demo.num_samples(),
                       "demo " + name + " was read with actions and timestamps of other lengths");
    }
  } catch (const Error& e) {
    fuzz::ExpectNamesInput(e.what(), path);
  }
  return 0;
}
