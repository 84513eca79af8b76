#include "hdf5_file.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <hdf5_hl.h>
#include <sundials/sundials_config.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <iterator>
#include <numeric>
#include <ranges>
#include <sstream>
#include <tuple>
#include <type_traits>
#include <utility>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

namespace h5io {

namespace {

/// HDF5 closes every file still open when the process exits (H5_term_library, atexit). A
/// file whose flush failed (a full disk) stays open after H5Fclose fails, and that exit-time
/// close crashed (SIGSEGV) after oddsweep had reported the error. Every file oddsweep opens
/// is closed by its own handle, so the exit-time cleanup is switched off before HDF5 starts
/// (H5dont_atexit only works before the library's first call: hence a static initializer).
const bool kNoHdf5ExitCleanup = [] {
  H5dont_atexit();
  return true;
}();

}  // namespace

std::string hdf5_error_detail() {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* error, void* out) -> herr_t {
        if (error->desc && *error->desc) *static_cast<std::string*>(out) = error->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

}  // namespace h5io

std::string hdf5_version() {
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
}

}  // namespace oddsweep
