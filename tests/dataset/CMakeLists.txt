find_package(HDF5 REQUIRED COMPONENTS C)
sail_add_test(dataset_test SOURCES dataset_test.cc DEPS sail_dataset ${HDF5_C_LIBRARIES} LABELS unit)
target_include_directories(dataset_test PRIVATE ${HDF5_C_INCLUDE_DIRS})
