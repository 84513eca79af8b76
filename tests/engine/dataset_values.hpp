// Every dataset of a results file outside /provenance, by value: how the end-to-end tests
// compare two files. h5diff's exit code is not enough: on objects it finds "not comparable"
// (another type or shape) it prints a warning and still exits 0.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>

#include <map>
#include <string>
#include <vector>

namespace oddsweep::test_support {

/// Every dataset outside /provenance, by path, as comparable bytes (variable-length strings
/// read as their text).
inline std::map<std::string, std::string> dataset_values(const std::string& file) {
  std::map<std::string, std::string> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  H5Ovisit(f, H5_INDEX_NAME, H5_ITER_NATIVE,
           [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
             const std::string path = name;
             if (info->type != H5O_TYPE_DATASET || path.rfind("provenance", 0) == 0) return 0;
             auto& values = *static_cast<std::map<std::string, std::string>*>(data);
             const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
             const hid_t type = H5Dget_type(d);
             const hid_t space = H5Dget_space(d);
             const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
             std::string bytes;
             if (H5Tis_variable_str(type) > 0) {
               std::vector<char*> text(n);
               const hid_t memory = H5Tcopy(H5T_C_S1);
               H5Tset_size(memory, H5T_VARIABLE);
               H5Tset_cset(memory, H5Tget_cset(type));
               EXPECT_GE(H5Dread(d, memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), 0) << path;
               for (char* t : text) bytes += std::string(t ? t : "") + '\0';
               H5Dvlen_reclaim(memory, space, H5P_DEFAULT, text.data());
               H5Tclose(memory);
             } else {
               bytes.resize(n * H5Tget_size(type));
               EXPECT_GE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()), 0) << path;
             }
             values[path] = bytes;
             H5Sclose(space);
             H5Tclose(type);
             H5Dclose(d);
             return 0;
           },
           &out);
  H5Fclose(f);
  return out;
}

}  // namespace oddsweep::test_support
