// Every dataset of a results file outside /provenance, by value: how the end-to-end tests
// compare two files. h5diff's exit code is not enough: on objects it finds "not comparable"
// (another type or shape) it prints a warning and still exits 0.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace oddsweep::test_support {

/// Every dataset outside /provenance, by path, as comparable bytes: its shape and element
/// size, then its values (variable-length strings read as their text). A file that cannot be
/// opened fails the test (two missing files are not equal).
inline std::map<std::string, std::string> dataset_values(const std::string& file) {
  std::map<std::string, std::string> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    ADD_FAILURE() << "dataset_values: cannot open " << file << " as an HDF5 file";
    return out;
  }
  H5Ovisit(
      f, H5_INDEX_NAME, H5_ITER_NATIVE,
      [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        const std::string path = name;
        if (info->type != H5O_TYPE_DATASET || path.rfind("provenance", 0) == 0) return 0;
        auto& values = *static_cast<std::map<std::string, std::string>*>(data);
        const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
        const hid_t type = H5Dget_type(d);
        const hid_t space = H5Dget_space(d);
        const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
        const int rank = H5Sget_simple_extent_ndims(space);
        std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
        H5Sget_simple_extent_dims(space, dims.data(), nullptr);
        std::string bytes = "size " + std::to_string(H5Tget_size(type)) + ", dims";
        for (hsize_t extent : dims) bytes.append(1, ' ').append(std::to_string(extent));
        bytes += '\0';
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
          std::string raw(n * H5Tget_size(type), '\0');
          EXPECT_GE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()), 0) << path;
          bytes += raw;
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

/// Two files equal in every dataset outside /provenance (or those of them whose path `compared`
/// accepts), value by value; the first dataset that differs or is in one file only says where
/// they differ.
inline ::testing::AssertionResult same_dataset_values(
    const std::string& a, const std::string& b,
    const std::function<bool(const std::string&)>& compared = {}) {
  std::map<std::string, std::string> in_a = dataset_values(a), in_b = dataset_values(b);
  if (compared) {
    std::erase_if(in_a, [&](const auto& entry) { return !compared(entry.first); });
    std::erase_if(in_b, [&](const auto& entry) { return !compared(entry.first); });
  }
  if (in_a.empty()) return ::testing::AssertionFailure() << a << " has no dataset compared";
  for (const auto& [path, bytes] : in_a) {
    const auto other = in_b.find(path);
    if (other == in_b.end()) {
      return ::testing::AssertionFailure() << "/" << path << " is in " << a << ", not in " << b;
    }
    if (other->second != bytes) {
      return ::testing::AssertionFailure()
             << "/" << path << " differs between " << a << " and " << b;
    }
  }
  for (const auto& [path, bytes] : in_b) {
    if (!in_a.contains(path)) {
      return ::testing::AssertionFailure() << "/" << path << " is in " << b << ", not in " << a;
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace oddsweep::test_support
