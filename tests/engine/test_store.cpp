// The results store: the HDF5 layout read back with the C API, xarray's view of it, the
// atomic commit, determinism (every dataset by value), and the summary of `oddsweep info`.
//
// The probe model below exists only to give the store a parameter table with units, a few
// observables and two recordable series; the store never builds a model.
#include "dataset_values.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "search.hpp"
#include "store.hpp"
#include "study.hpp"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;

ModelInfo probe_model() {
  ModelInfo m;
  m.name = "probe";
  m.summary = "parameter table for store tests";
  m.parameters = {
      {"kappa", 48e-3, "N m/rad", 0.0, 1.0, "hinge stiffness", false},
      {"kappa_a", 0.0, "N m/rad", -1.0, 1.0, "odd stiffness", false},
      {"Gamma", 1e-2, "N m s/rad", 0.0, 1.0, "hinge damping", false},
      {"I", 1e-3, "kg m^2", 1e-6, 1.0, "moment of inertia", false},
      {"tau_max", 12e-3, "N m", 0.0, 1.0, "motor saturation torque", false},
      {"cells", 2, "1", 1, 100, "number of cells", true},
  };
  m.observables = {{"amplitude", "rad", "limit-cycle amplitude |z|", 1},
                   {"frequency", "rad/s", "angular frequency of the cycle", 1},
                   {"energy", "J", "mean elastic energy", 1}};
  m.series = {{"angles", "rad", "hinge angles", 2}, {"energy_t", "J", "elastic energy", 1}};
  m.create = [](const ParameterValues&) -> std::unique_ptr<Model> {
    throw ModelError("the probe model is a parameter table only");
  };
  return m;
}

/// A study as parse_study_text would return it: fixed `cells`, tau_max left at its default,
/// kappa_a derived from the constant xi, the given axes.
Study probe_study(Combine combine, std::vector<Axis> axes) {
  Study s;
  s.path = "probe.yaml";
  s.name = combine == Combine::product ? "probe_product" : "probe_zip";
  s.model = "probe";
  s.description = "odd drive \xce\xba_a from the ratio \xce\xbe";  // UTF-8 kappa, xi
  s.constants = {{"xi", 0.5}};
  s.parameters = {{"cells", 3}};
  s.axes = std::move(axes);
  s.combine = combine;
  s.derived = {{"kappa_a", "xi * Gamma * sqrt(kappa / I)"}};
  s.integrator.rtol = 1e-9;
  s.integrator.t_end = 25.0;
  s.observables = {"frequency", "amplitude"};  // not the model's order
  s.text = "study: " + s.name + "\nmodel: probe\ndescription: " + s.description +
           "\nconstants: {xi: 0.5}\nparameters: {cells: 3}\n# axes and derived as above\n";
  s.sha256 = sha256_hex(s.text);
  return s;
}

std::vector<Axis> product_axes() {
  return {{"kappa", {0.02, 0.03, 0.04}},
          {"I", {1e-3, 2e-3, 3e-3, 4e-3}},
          {"Gamma", {0.01, 0.02, 0.03, 0.04, 0.05}}};
}

std::vector<Axis> zip_axes() {
  return {{"kappa", {0.02, 0.025, 0.03, 0.035, 0.04, 0.045}},
          {"I", {1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3}}};
}

// Every result is a known function of its index, so a value read back names its job.
double amplitude_of(std::uint64_t j) { return 1000.0 + 0.5 * static_cast<double>(j); }
double frequency_of(std::uint64_t j) { return -static_cast<double>(j) / 8.0; }
JobStatus status_of(std::uint64_t j) {
  return j % 11 == 0 ? JobStatus::too_many_steps : JobStatus::ok;
}
std::string message_of(std::uint64_t j) {
  return status_of(j) == JobStatus::ok ? "" : "max_steps reached (job " + std::to_string(j) + ")";
}

JobResult result_of(std::uint64_t j) {
  JobResult r;
  r.index = j;
  r.status = status_of(j);
  r.message = message_of(j);
  r.observables = {frequency_of(j), amplitude_of(j)};  // study order
  r.solver_steps = static_cast<long>(100 + j);
  return r;
}

/// Jobs never written in the product tests: they must read back as NaN / not_run.
const std::vector<std::uint64_t> kUnwritten = {7, 31, 59};

/// The jobs of `total` minus kUnwritten, shuffled with a fixed seed and cut into batches of
/// 1 to 13 results: runs of consecutive indices inside a batch cross rows of every axis.
std::vector<std::vector<JobResult>> shuffled_batches(std::uint64_t total, unsigned seed) {
  std::vector<std::uint64_t> jobs;
  for (std::uint64_t j = 0; j < total; ++j) {
    if (std::find(kUnwritten.begin(), kUnwritten.end(), j) == kUnwritten.end()) jobs.push_back(j);
  }
  std::mt19937 rng(seed);
  // Shuffle blocks of consecutive jobs, and the jobs within each block, so that batches hold
  // consecutive runs in scrambled order.
  std::vector<std::vector<JobResult>> batches;
  for (std::size_t at = 0; at < jobs.size();) {
    const std::size_t n = std::min<std::size_t>(1 + rng() % 13, jobs.size() - at);
    std::vector<JobResult> batch;
    for (std::size_t k = 0; k < n; ++k) batch.push_back(result_of(jobs[at + k]));
    std::shuffle(batch.begin(), batch.end(), rng);
    batches.push_back(std::move(batch));
    at += n;
  }
  std::shuffle(batches.begin(), batches.end(), rng);
  return batches;
}

RunProvenance provenance(const std::string& host) {
  RunProvenance p;
  p.host = host;
  p.user = "tester";
  p.started = "2024-01-01T00:00:00Z";
  p.finished = "2024-01-01T00:01:00Z";
  p.threads = 4;
  p.command_line = "oddsweep run x";
  return p;
}

/// Writes `study` to `path` through fill(writer, plan), commits, and returns the path.
template <typename Fill>
fs::path write_results(const fs::path& path, const Study& study, const ModelInfo& model,
                       Fill fill) {
  const Plan plan(study, model);
  ResultWriter writer(path.string(), study, model, plan);
  fill(writer, plan);
  writer.commit();
  return path;
}

/// Writes the jobs of `indices`, in that order, as one batch.
void write_jobs(ResultWriter& writer, std::initializer_list<std::uint64_t> indices) {
  std::vector<JobResult> batch;
  for (std::uint64_t j : indices) batch.push_back(result_of(j));
  writer.write(batch);
}

fs::path scratch_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("oddsweep_test_store_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// ---- reading back with the C API ---------------------------------------------------------

/// An HDF5 identifier closed at scope exit.
class Hid {
 public:
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Hid() {
    if (id_ >= 0) close_(id_);
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  operator hid_t() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

std::vector<hsize_t> dims_of(hid_t dataset) {
  Hid space(H5Dget_space(dataset), H5Sclose);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return dims;
}

template <typename T>
std::vector<T> read_values(hid_t parent, const std::string& name, hid_t type) {
  Hid dataset(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  EXPECT_GE(dataset, 0) << name;
  const auto dims = dims_of(dataset);
  std::vector<T> values(std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>()));
  EXPECT_GE(H5Dread(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0) << name;
  return values;
}

std::vector<std::string> read_strings(hid_t parent, const std::string& name) {
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  std::vector<char*> raw = read_values<char*>(parent, name, type);
  std::vector<std::string> out;
  for (char* s : raw) {
    out.emplace_back(s ? s : "");
    H5free_memory(s);
  }
  return out;
}

std::string text_attribute(hid_t object, const std::string& name) {
  Hid attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (attribute < 0) return "<missing " + name + ">";
  Hid type(H5Aget_type(attribute), H5Tclose);
  EXPECT_GT(H5Tis_variable_str(type), 0) << name;
  EXPECT_EQ(H5Tget_cset(type), H5T_CSET_UTF8) << name;
  char* text = nullptr;
  H5Aread(attribute, type, &text);
  std::string out = text ? text : "";
  H5free_memory(text);
  return out;
}

template <typename T>
std::vector<T> numeric_attribute(hid_t object, const std::string& name, hid_t type) {
  Hid attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
  EXPECT_GE(attribute, 0) << name;
  Hid space(H5Aget_space(attribute), H5Sclose);
  std::vector<T> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  H5Aread(attribute, type, values.data());
  return values;
}

double double_attribute(hid_t object, const std::string& name) {
  return numeric_attribute<double>(object, name, H5T_NATIVE_DOUBLE).at(0);
}

bool has_attribute(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

/// The name of the dimension scale attached to axis `axis` of a dataset, "" when none.
std::string scale_name(hid_t parent, const std::string& dataset_name, unsigned axis) {
  Hid dataset(H5Dopen2(parent, dataset_name.c_str(), H5P_DEFAULT), H5Dclose);
  std::string name;
  H5DSiterate_scales(
      dataset, axis, nullptr,
      [](hid_t, unsigned, hid_t scale, void* out) -> herr_t {
        char buffer[256] = {0};
        H5Iget_name(scale, buffer, sizeof buffer);
        *static_cast<std::string*>(out) = buffer;
        return 1;
      },
      &name);
  return name;
}

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
  const ModelInfo model = probe_model();
};

// ---- product sweeps ----------------------------------------------------------------------

fs::path write_product(const fs::path& path, const ModelInfo& model, unsigned seed,
                       const std::string& host) {
  return write_results(path, probe_study(Combine::product, product_axes()), model,
                       [&](ResultWriter& writer, const Plan& plan) {
                         for (const auto& b : shuffled_batches(plan.job_count(), seed)) {
                           writer.write(b);
                         }
                         writer.write_provenance(provenance(host));
                       });
}

TEST_F(StoreTest, ProductSweepReadsBackWithShapesValuesAndFill) {
  const fs::path path = write_product(scratch_dir("product") / "out.h5", model, 1, "a");
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  ASSERT_GE(file, 0);

  const std::vector<hsize_t> shape{3, 4, 5};
  for (const char* name : {"amplitude", "frequency", "status", "message", "solver_steps"}) {
    Hid dataset(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
    ASSERT_GE(dataset, 0) << name;
    EXPECT_EQ(dims_of(dataset), shape) << name;
    EXPECT_EQ(scale_name(file, name, 0), "/kappa") << name;
    EXPECT_EQ(scale_name(file, name, 1), "/I") << name;
    EXPECT_EQ(scale_name(file, name, 2), "/Gamma") << name;
  }
  EXPECT_LT(H5Lexists(file, "energy", H5P_DEFAULT), 1) << "energy is not a stored observable";

  // Coordinates are dimension scales named as the axes, with the axis values.
  for (const auto& axis : product_axes()) {
    Hid scale(H5Dopen2(file, axis.name.c_str(), H5P_DEFAULT), H5Dclose);
    EXPECT_GT(H5DSis_scale(scale), 0) << axis.name;
    EXPECT_EQ(read_values<double>(file, axis.name, H5T_NATIVE_DOUBLE), axis.values);
  }
  Hid kappa(H5Dopen2(file, "kappa", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(text_attribute(kappa, "units"), "N m/rad");
  EXPECT_EQ(text_attribute(kappa, "long_name"), "hinge stiffness");

  // Row-major: job j = (i_kappa * 4 + i_I) * 5 + i_Gamma.
  const auto amplitude = read_values<double>(file, "amplitude", H5T_NATIVE_DOUBLE);
  const auto frequency = read_values<double>(file, "frequency", H5T_NATIVE_DOUBLE);
  const auto status = read_values<std::int32_t>(file, "status", H5T_NATIVE_INT32);
  const auto steps = read_values<std::int64_t>(file, "solver_steps", H5T_NATIVE_INT64);
  const auto messages = read_strings(file, "message");
  ASSERT_EQ(amplitude.size(), 60u);
  for (std::uint64_t j = 0; j < 60; ++j) {
    const bool unwritten = std::find(kUnwritten.begin(), kUnwritten.end(), j) != kUnwritten.end();
    if (unwritten) {
      EXPECT_TRUE(std::isnan(amplitude[j])) << j;
      EXPECT_TRUE(std::isnan(frequency[j])) << j;
      EXPECT_EQ(status[j], -1) << j;
      EXPECT_EQ(steps[j], 0) << j;
      EXPECT_EQ(messages[j], "") << j;
    } else {
      EXPECT_EQ(amplitude[j], amplitude_of(j)) << j;
      EXPECT_EQ(frequency[j], frequency_of(j)) << j;
      EXPECT_EQ(status[j], static_cast<std::int32_t>(status_of(j))) << j;
      EXPECT_EQ(steps[j], static_cast<std::int64_t>(100 + j)) << j;
      EXPECT_EQ(messages[j], message_of(j)) << j;
    }
  }

  // Observables carry their model's units and meaning, a NaN fill value and _FillValue.
  Hid amp(H5Dopen2(file, "amplitude", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(text_attribute(amp, "units"), "rad");
  EXPECT_EQ(text_attribute(amp, "long_name"), "limit-cycle amplitude |z|");
  EXPECT_TRUE(std::isnan(double_attribute(amp, "_FillValue")));
  Hid freq(H5Dopen2(file, "frequency", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(text_attribute(freq, "units"), "rad/s");
  {
    Hid create(H5Dget_create_plist(amp), H5Pclose);
    double fill = 0;
    H5Pget_fill_value(create, H5T_NATIVE_DOUBLE, &fill);
    EXPECT_TRUE(std::isnan(fill));
    EXPECT_EQ(H5Pget_layout(create), H5D_CHUNKED);
    std::vector<hsize_t> chunk(3);
    H5Pget_chunk(create, 3, chunk.data());
    EXPECT_EQ(chunk, shape) << "60 jobs fit one chunk";
    bool deflated = false;
    for (int f = 0; f < H5Pget_nfilters(create); ++f) {
      unsigned flags = 0;
      std::size_t n = 0;
      deflated |= H5Pget_filter2(create, static_cast<unsigned>(f), &flags, &n, nullptr, 0, nullptr,
                                 nullptr) == H5Z_FILTER_DEFLATE;
    }
    EXPECT_TRUE(deflated);
  }

  // Status: CF flags, one per entry of status_table() in its order; fill not_run = -1.
  Hid status_set(H5Dopen2(file, "status", H5P_DEFAULT), H5Dclose);
  std::vector<std::int32_t> codes;
  std::string names;
  for (const auto& [code, name] : status_table()) {
    codes.push_back(code);
    names += (names.empty() ? "" : " ") + name;
  }
  EXPECT_EQ(names.rfind("not_run ok solver_failure too_many_steps ", 0), 0u) << names;
  EXPECT_EQ(text_attribute(status_set, "flag_meanings"), names);
  EXPECT_EQ(numeric_attribute<std::int32_t>(status_set, "flag_values", H5T_NATIVE_INT32), codes);
  EXPECT_FALSE(has_attribute(status_set, "_FillValue")) << "would make xarray mask not_run";
}

TEST_F(StoreTest, RootAttributesDescribeTheStudy) {
  const fs::path path = write_product(scratch_dir("attributes") / "out.h5", model, 2, "a");
  const Study study = probe_study(Combine::product, product_axes());
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  Hid root(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(text_attribute(root, "study"), "probe_product");
  EXPECT_EQ(text_attribute(root, "model"), "probe");
  EXPECT_EQ(text_attribute(root, "description"), study.description);
  EXPECT_EQ(text_attribute(root, "study_text"), study.text);
  EXPECT_EQ(text_attribute(root, "study_sha256"), sha256_hex(study.text));
  const std::string version = text_attribute(root, "engine_version");
  EXPECT_EQ(std::count(version.begin(), version.end(), '.'), 2) << version;
  EXPECT_EQ(text_attribute(root, "hdf5_version"), "1.10.8");
  EXPECT_EQ(text_attribute(root, "sundials_version"), "6.4.1");
  EXPECT_FALSE(text_attribute(root, "git_commit").empty());
  EXPECT_EQ(text_attribute(root, "combine"), "product");
  EXPECT_EQ(text_attribute(root, "axes"), "kappa I Gamma");
  EXPECT_EQ(text_attribute(root, "observables"), "frequency amplitude");
  EXPECT_EQ(numeric_attribute<std::int64_t>(root, "job_count", H5T_NATIVE_INT64).at(0), 60);
  // The integrator settings used: the study's overrides and the model's defaults.
  EXPECT_EQ(text_attribute(root, "method"), "cvode_bdf");
  EXPECT_EQ(text_attribute(root, "linear_solver"), "automatic");
  EXPECT_EQ(double_attribute(root, "rtol"), 1e-9);
  EXPECT_EQ(double_attribute(root, "atol"), 1e-10);
  EXPECT_EQ(double_attribute(root, "t_end"), 25.0);
  EXPECT_EQ(numeric_attribute<std::int64_t>(root, "max_steps", H5T_NATIVE_INT64).at(0), 1000000);
  EXPECT_EQ(double_attribute(root, "sample_dt"), 0.01);
  EXPECT_EQ(double_attribute(root, "record_dt"), 0.01);
  // Parameters with one value for the study: fixed (cells) and default (tau_max).
  EXPECT_EQ(double_attribute(root, "cells"), 3.0);
  EXPECT_EQ(text_attribute(root, "cells_units"), "1");
  EXPECT_EQ(double_attribute(root, "tau_max"), 12e-3);
  EXPECT_EQ(text_attribute(root, "tau_max_units"), "N m");
  // Swept and derived parameters vary by job: no root value.
  for (const char* varying : {"kappa", "I", "Gamma", "kappa_a"}) {
    EXPECT_FALSE(has_attribute(root, varying)) << varying;
  }
  EXPECT_EQ(text_attribute(root, "derived:kappa_a"), "xi * Gamma * sqrt(kappa / I)");
  EXPECT_EQ(double_attribute(root, "constant:xi"), 0.5);
  // Provenance is kept apart.
  Hid prov(H5Gopen2(file, "provenance", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(text_attribute(prov, "host"), "a");
  EXPECT_EQ(text_attribute(prov, "user"), "tester");
  EXPECT_EQ(text_attribute(prov, "started"), "2024-01-01T00:00:00Z");
  EXPECT_EQ(text_attribute(prov, "finished"), "2024-01-01T00:01:00Z");
  EXPECT_EQ(numeric_attribute<std::int64_t>(prov, "threads", H5T_NATIVE_INT64).at(0), 4);
  EXPECT_EQ(text_attribute(prov, "command_line"), "oddsweep run x");
}

// ---- zip sweeps and studies without axes -------------------------------------------------

TEST_F(StoreTest, ZipSweepUsesOneJobDimensionWithAxesAlongIt) {
  const fs::path path =
      write_results(scratch_dir("zip") / "zip.h5", probe_study(Combine::zip, zip_axes()), model,
                    [](ResultWriter& writer, const Plan&) {
                      write_jobs(writer, {5, 0, 2, 1});
                    });
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  Hid job(H5Dopen2(file, "job", H5P_DEFAULT), H5Dclose);
  EXPECT_GT(H5DSis_scale(job), 0);
  EXPECT_EQ(read_values<std::int64_t>(file, "job", H5T_NATIVE_INT64),
            (std::vector<std::int64_t>{0, 1, 2, 3, 4, 5}));
  for (const auto& axis : zip_axes()) {
    EXPECT_EQ(read_values<double>(file, axis.name, H5T_NATIVE_DOUBLE), axis.values);
    EXPECT_EQ(scale_name(file, axis.name, 0), "/job");
  }
  for (const char* name : {"amplitude", "frequency", "status", "message", "solver_steps"}) {
    Hid dataset(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
    EXPECT_EQ(dims_of(dataset), std::vector<hsize_t>{6}) << name;
    EXPECT_EQ(scale_name(file, name, 0), "/job") << name;
    // The axes along `job`, then the derived parameter: coordinates of every job.
    EXPECT_EQ(text_attribute(dataset, "coordinates"), "kappa I kappa_a") << name;
  }
  const auto amplitude = read_values<double>(file, "amplitude", H5T_NATIVE_DOUBLE);
  EXPECT_EQ(amplitude[0], amplitude_of(0));
  EXPECT_EQ(amplitude[2], amplitude_of(2));
  EXPECT_TRUE(std::isnan(amplitude[3]));
  EXPECT_TRUE(std::isnan(amplitude[4]));
  EXPECT_EQ(amplitude[5], amplitude_of(5));
  Hid root(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(text_attribute(root, "combine"), "zip");
}

TEST_F(StoreTest, StudyWithoutAxesHasOneJob) {
  const fs::path path =
      write_results(scratch_dir("single") / "single.h5", probe_study(Combine::product, {}), model,
                    [](ResultWriter& writer, const Plan&) { write_jobs(writer, {0}); });
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  EXPECT_EQ(read_values<std::int64_t>(file, "job", H5T_NATIVE_INT64), std::vector<std::int64_t>{0});
  EXPECT_EQ(scale_name(file, "amplitude", 0), "/job");
  EXPECT_EQ(read_values<double>(file, "amplitude", H5T_NATIVE_DOUBLE),
            std::vector<double>{amplitude_of(0)});
  Hid amp(H5Dopen2(file, "amplitude", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(text_attribute(amp, "coordinates"), "kappa_a");  // the derived parameter only
}

// ---- what xarray sees --------------------------------------------------------------------

/// Runs a Python check with the Debian interpreter that has xarray and h5netcdf; its exit
/// status says whether every assertion held.
int run_python(const fs::path& dir, const std::string& script) {
  const fs::path file = dir / "check.py";
  std::ofstream(file) << script;
  const std::string command =
      "/usr/bin/python3 '" + file.string() + "' > '" + (dir / "check.log").string() + "' 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream log(dir / "check.log");
  std::cerr << log.rdbuf();
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_F(StoreTest, XarrayWithH5netcdfSeesNamedDimensionsAndCoordinates) {
  const fs::path dir = scratch_dir("xarray");
  write_product(dir / "product.h5", model, 3, "a");
  write_results(dir / "zip.h5", probe_study(Combine::zip, zip_axes()), model,
                [](ResultWriter& writer, const Plan&) {
                  write_jobs(writer, {3, 4});
                });
  const std::string script = R"(
import math, sys
import numpy as np, xarray as xr
p = xr.open_dataset(sys.argv[0].replace('check.py', 'product.h5'), engine='h5netcdf')
assert p['amplitude'].dims == ('kappa', 'I', 'Gamma'), p['amplitude'].dims
assert dict(p.sizes) == {'kappa': 3, 'I': 4, 'Gamma': 5}, dict(p.sizes)
assert set(p.coords) == {'kappa', 'I', 'Gamma', 'kappa_a'}, set(p.coords)
assert p['kappa_a'].dims == ('kappa', 'I', 'Gamma'), p['kappa_a'].dims
assert not any(d.startswith('phony_dim') for d in p.dims)
np.testing.assert_array_equal(p['kappa'].values, [0.02, 0.03, 0.04])
assert p['amplitude'].attrs['units'] == 'rad'
assert p['kappa'].attrs['units'] == 'N m/rad'
assert float(p['amplitude'].sel(kappa=0.03, I=2e-3, Gamma=0.04)) == 1000 + 0.5 * 28
assert math.isnan(float(p['amplitude'].isel(kappa=0, I=1, Gamma=2)))  # job 7
assert p['status'].dtype == np.int32, p['status'].dtype
assert int(p['status'].isel(kappa=0, I=1, Gamma=2)) == -1
assert p['status'].attrs['flag_meanings'].split()[2] == 'solver_failure'
assert list(p['status'].attrs['flag_values'])[:4] == [-1, 0, 1, 2]
assert p['message'].isel(kappa=0, I=0, Gamma=0).item() == 'max_steps reached (job 0)'
assert p.attrs['study'] == 'probe_product' and p.attrs['cells'] == 3.0
assert p.attrs['derived:kappa_a'] == 'xi * Gamma * sqrt(kappa / I)'
z = xr.open_dataset(sys.argv[0].replace('check.py', 'zip.h5'), engine='h5netcdf')
assert z['amplitude'].dims == ('job',), z['amplitude'].dims
assert set(z.coords) == {'job', 'kappa', 'I', 'kappa_a'}, set(z.coords)
assert z['kappa'].dims == ('job',)
np.testing.assert_array_equal(z['job'].values, np.arange(6))
np.testing.assert_array_equal(z['I'].values, [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3])
assert float(z['amplitude'].sel(job=4)) == 1002.0
assert float(z['frequency'].where(z['kappa'] == 0.035, drop=True)) == -3 / 8
print('xarray ok')
)";
  EXPECT_EQ(run_python(dir, script), 0);
}

// ---- atomicity ---------------------------------------------------------------------------

TEST_F(StoreTest, UncommittedWriterLeavesNothingAndNeverTouchesTheFinalPath) {
  const fs::path dir = scratch_dir("atomic");
  const fs::path path = dir / "out.h5";
  std::ofstream(path) << "previous results";
  const Study study = probe_study(Combine::product, product_axes());
  const Plan plan(study, model);
  {
    ResultWriter writer(path.string(), study, model, plan);
    EXPECT_TRUE(fs::exists(dir / "out.h5.partial"));
    write_jobs(writer, {1, 2});
    std::ifstream previous(path);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(previous), {}), "previous results");
  }  // no commit: as when the run is interrupted or fails
  EXPECT_FALSE(fs::exists(dir / "out.h5.partial"));
  std::ifstream previous(path);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(previous), {}), "previous results");

  {
    ResultWriter writer(path.string(), study, model, plan);
    writer.commit();
  }
  EXPECT_FALSE(fs::exists(dir / "out.h5.partial"));
  EXPECT_GT(H5Fis_hdf5(path.c_str()), 0) << "commit replaced the previous file";
  EXPECT_EQ(std::vector<fs::path>(fs::directory_iterator(dir), {}).size(), 1u);
}

TEST_F(StoreTest, FailuresAreStoreErrorsNamingTheFile) {
  const fs::path dir = scratch_dir("errors");
  const Study study = probe_study(Combine::product, product_axes());
  const Plan plan(study, model);
  const std::string missing = (dir / "no_such_dir" / "out.h5").string();
  try {
    ResultWriter writer(missing, study, model, plan);
    FAIL() << "created a file in a missing directory";
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(missing + ".partial"), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
    EXPECT_NE(what.find("check that the directory exists"), std::string::npos) << what;
  }

  // A constructor that fails after creating the partial file removes it.
  Study bad_record = study;
  bad_record.record = RecordSpec{{999}, {}};
  EXPECT_THROW(ResultWriter((dir / "bad.h5").string(), bad_record, model, plan), StoreError);
  EXPECT_FALSE(fs::exists(dir / "bad.h5.partial"));

  const fs::path path = dir / "out.h5";
  ResultWriter writer(path.string(), study, model, plan);
  EXPECT_THROW(write_jobs(writer, {60}), StoreError);
  JobResult short_row = result_of(4);
  short_row.observables.pop_back();
  std::vector<JobResult> wrong_width{short_row};
  EXPECT_THROW(writer.write(wrong_width), StoreError);
  EXPECT_THROW(write_jobs(writer, {1, 2, 4, 5, 4}), StoreError);
  JobResult stray = result_of(6);
  stray.series_times = {0.0};
  stray.series = {1.0, 2.0, 3.0};
  std::vector<JobResult> unrecorded{result_of(8), stray};
  EXPECT_THROW(writer.write(unrecorded), StoreError) << "job 6 is not in record.jobs";
  writer.commit();
  EXPECT_THROW(write_jobs(writer, {1}), StoreError) << "after commit";

  // A rejected batch writes nothing, not even its valid jobs.
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  const auto status = read_values<std::int32_t>(file, "status", H5T_NATIVE_INT32);
  EXPECT_EQ(std::count(status.begin(), status.end(), -1), 60);
}

// ---- determinism -------------------------------------------------------------------------

TEST_F(StoreTest, TwoRunsHaveTheSameValuesExceptProvenance) {
  const fs::path dir = scratch_dir("determinism");
  // Different batch orders and different hosts: the same values in every dataset.
  write_product(dir / "a.h5", model, 11, "host-a");
  write_product(dir / "b.h5", model, 12, "host-b");
  EXPECT_TRUE(test_support::same_dataset_values(dir / "a.h5", dir / "b.h5"));

  // A difference in one value is seen (so the check above can fail).
  write_results(dir / "c.h5", probe_study(Combine::product, product_axes()), model,
                [](ResultWriter& writer, const Plan& plan) {
                  for (const auto& b : shuffled_batches(plan.job_count(), 11)) writer.write(b);
                  JobResult changed = result_of(20);
                  changed.observables[1] = std::nextafter(amplitude_of(20), 0.0);
                  std::vector<JobResult> batch{changed};
                  writer.write(batch);  // a job written again: the last write wins
                });
  EXPECT_FALSE(test_support::same_dataset_values(dir / "a.h5", dir / "c.h5"));
  // A file that cannot be opened fails the test (two of them would otherwise be equal).
  EXPECT_NONFATAL_FAILURE(test_support::dataset_values((dir / "none.h5").string()), "cannot open");
}

/// The process's peak resident memory so far.
long peak_memory_kib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

TEST_F(StoreTest, MillionJobFileIsSmallAndMemoryStaysBounded) {
  const fs::path dir = scratch_dir("million");
  std::vector<Axis> axes(2);
  axes[0].name = "kappa";
  axes[1].name = "I";
  for (int i = 0; i < 1000; ++i) {
    axes[0].values.push_back(0.001 * (i + 1));
    axes[1].values.push_back(1e-6 * (i + 1));
  }
  const Study study = probe_study(Combine::product, axes);
  const Plan plan(study, model);
  ASSERT_EQ(plan.job_count(), 1'000'000u);
  {  // untouched: the fill value is not stored
    ResultWriter writer((dir / "empty.h5").string(), study, model, plan);
    writer.commit();
  }
  EXPECT_LT(fs::file_size(dir / "empty.h5"), 64u * 1024u);
  const long peak_before = peak_memory_kib();
  {  // every job written in batches of 4096, values of low entropy as for a plateau
    ResultWriter writer((dir / "full.h5").string(), study, model, plan);
    std::vector<JobResult> batch;
    for (std::uint64_t first = 0; first < plan.job_count(); first += 4096) {
      batch.clear();
      for (std::uint64_t j = first; j < std::min<std::uint64_t>(first + 4096, 1'000'000); ++j) {
        JobResult r;
        r.index = j;
        r.status = JobStatus::ok;
        r.observables = {2.0, 0.25 * static_cast<double>(j % 8)};
        r.solver_steps = 512;
        batch.push_back(std::move(r));
      }
      writer.write(batch);
    }
    writer.commit();
  }
  // Held as arrays, the results would take 10^6 x (8 + 8 + 4 + 8 + 8) bytes = 36 MB (two
  // observables, status, steps, message pointers); the writer holds one batch and a few
  // chunks per dataset (measured: about 17 MB at 10^6 and at 4 10^6 jobs alike).
  const long growth = peak_memory_kib() - peak_before;
  const auto size = fs::file_size(dir / "full.h5");
  std::cerr << "10^6-job file: " << size << " bytes; peak memory grew by " << growth
            << " KiB while writing\n";
  // Under 1 MB of results, plus the row checksums: 4 bytes a job (uint32 CRCs), random by
  // nature, so deflate cannot shrink them, and the derived kappa_a: 8 bytes a job, products
  // of the axes whose low bits deflate cannot shrink either (measured: 10.2 MB in all at 10^6
  // jobs).
  EXPECT_LT(size, 1'000'000u + (4u + 8u) * 1'000'000u);
  EXPECT_LT(growth, 24 * 1024);
  // Chunks of 65 x 1000 jobs, batches of 4096: every run crosses rows and chunks.
  Hid file(H5Fopen((dir / "full.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  const auto amplitude = read_values<double>(file, "amplitude", H5T_NATIVE_DOUBLE);
  ASSERT_EQ(amplitude.size(), 1'000'000u);
  for (std::size_t j = 0; j < amplitude.size(); ++j) {
    if (amplitude[j] != 0.25 * static_cast<double>(j % 8)) FAIL() << "job " << j;
  }
}

// ---- threshold and series ----------------------------------------------------------------

ThresholdResult curve_threshold() {
  ThresholdResult t;
  t.spec.parameter = "kappa_a";
  t.spec.lower = 0.0;
  t.spec.upper = 0.05;
  t.spec.xtol = 1e-12;
  t.algorithm = "NLOPT_LN_COBYLA";
  t.curve_axes = {{"Gamma", {0.01, 0.02, 0.03}}};
  for (int k = 0; k < 3; ++k) {
    ThresholdPoint p;
    p.axis_values = {t.curve_axes[0].values[static_cast<std::size_t>(k)]};
    if (k == 2) {  // as the search leaves a point whose scan found no sign change
      p.message = "no sign change in [0, 0.05]";
      t.points.push_back(p);
      continue;
    }
    p.found = true;
    p.value = 0.01 * (k + 1);
    p.criterion = 1e-13;
    p.bracket_lower = p.value - 1e-12;
    p.bracket_upper = p.value + 1e-12;
    p.evaluations = 20 + k;
    p.nlopt_result = "NLOPT_XTOL_REACHED";
    p.hopf = true;
    p.frequency = 6.9282;
    p.period = 2 * std::numbers::pi / 6.9282;
    p.crossing_speed = 144.3;
    if (k == 0) {
      p.criticality = Criticality::supercritical;
      p.lyapunov_coefficient = -0.25;
      p.lyapunov_error = 1e-7;
      p.radius_squared_slope = 577.2;
    }
    t.points.push_back(p);
  }
  return t;
}

TEST_F(StoreTest, ThresholdCurveIsAGroupOverTheCurveAxes) {
  const fs::path path = write_results(
      scratch_dir("threshold") / "t.h5", probe_study(Combine::product, product_axes()), model,
      [](ResultWriter& writer, const Plan&) {
        writer.write_threshold(curve_threshold());
        EXPECT_THROW(writer.write_threshold(curve_threshold()), StoreError);
      });
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  Hid group(H5Gopen2(file, "threshold", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(text_attribute(group, "parameter"), "kappa_a");
  EXPECT_EQ(text_attribute(group, "criterion"), "growth_rate");
  EXPECT_EQ(text_attribute(group, "algorithm"), "NLOPT_LN_COBYLA");
  EXPECT_EQ(numeric_attribute<double>(group, "bracket", H5T_NATIVE_DOUBLE),
            (std::vector<double>{0.0, 0.05}));
  EXPECT_EQ(double_attribute(group, "xtol"), 1e-12);
  EXPECT_EQ(read_values<double>(group, "Gamma", H5T_NATIVE_DOUBLE),
            (std::vector<double>{0.01, 0.02, 0.03}));
  Hid gamma(H5Dopen2(group, "Gamma", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(text_attribute(gamma, "units"), "N m s/rad");
  for (const char* name :
       {"value", "criterion", "found", "bracket_lower", "bracket_upper", "evaluations", "hopf",
        "frequency", "period", "crossing_speed", "nlopt_result", "message", "roundoff_limited",
        "criticality", "lyapunov_coefficient", "lyapunov_error", "radius_squared_slope"}) {
    Hid dataset(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
    ASSERT_GE(dataset, 0) << name;
    EXPECT_EQ(dims_of(dataset), std::vector<hsize_t>{3}) << name;
    EXPECT_EQ(scale_name(group, name, 0), "/threshold/Gamma") << name;
  }
  const auto value = read_values<double>(group, "value", H5T_NATIVE_DOUBLE);
  EXPECT_EQ(value[0], 0.01);
  EXPECT_EQ(value[1], 0.02);
  EXPECT_TRUE(std::isnan(value[2])) << "not found";
  EXPECT_EQ(read_values<std::int8_t>(group, "found", H5T_NATIVE_INT8),
            (std::vector<std::int8_t>{1, 1, 0}));
  EXPECT_EQ(read_values<std::int32_t>(group, "evaluations", H5T_NATIVE_INT32),
            (std::vector<std::int32_t>{20, 21, 0}));  // a true count: no bracket, no refinement
  // What the point without a crossing does not have is NaN, never 0.
  for (const char* name : {"criterion", "bracket_lower", "bracket_upper", "frequency", "period",
                           "crossing_speed", "lyapunov_coefficient", "radius_squared_slope"}) {
    EXPECT_TRUE(std::isnan(read_values<double>(group, name, H5T_NATIVE_DOUBLE)[2])) << name;
  }
  EXPECT_EQ(read_values<double>(group, "bracket_lower", H5T_NATIVE_DOUBLE)[1], 0.02 - 1e-12);
  EXPECT_EQ(read_values<double>(group, "frequency", H5T_NATIVE_DOUBLE)[1], 6.9282);
  EXPECT_EQ(read_strings(group, "message")[2], "no sign change in [0, 0.05]");
  EXPECT_EQ(read_strings(group, "nlopt_result")[0], "NLOPT_XTOL_REACHED");
  EXPECT_EQ(read_strings(group, "criticality"),
            (std::vector<std::string>{"supercritical", "", ""}));
  const auto l1 = read_values<double>(group, "lyapunov_coefficient", H5T_NATIVE_DOUBLE);
  EXPECT_EQ(l1[0], -0.25);
  EXPECT_TRUE(std::isnan(l1[1])) << "not computed";
  EXPECT_EQ(read_values<double>(group, "radius_squared_slope", H5T_NATIVE_DOUBLE)[0], 577.2);
  Hid value_set(H5Dopen2(group, "value", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(text_attribute(value_set, "units"), "N m/rad");
  Hid speed(H5Dopen2(group, "crossing_speed", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(text_attribute(speed, "units"), "(1/s)/(N m/rad)");
}

/// curve_threshold()'s first point alone, as for a study without other axes.
ThresholdResult point_threshold() {
  ThresholdResult t = curve_threshold();
  t.curve_axes.clear();
  t.points.resize(1);
  return t;
}

TEST_F(StoreTest, ThresholdWithoutCurveAxesIsOnePoint) {
  const fs::path path = write_results(
      scratch_dir("threshold_point") / "t.h5", probe_study(Combine::product, {}), model,
      [](ResultWriter& writer, const Plan&) { writer.write_threshold(point_threshold()); });
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  Hid group(H5Gopen2(file, "threshold", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(read_values<double>(group, "value", H5T_NATIVE_DOUBLE), std::vector<double>{0.01});
  EXPECT_EQ(scale_name(group, "value", 0), "/threshold/point");
  EXPECT_EQ(read_values<double>(group, "frequency", H5T_NATIVE_DOUBLE),
            std::vector<double>{6.9282});
}

TEST_F(StoreTest, RecordedSeriesAreStoredPerJob) {
  Study study = probe_study(Combine::product, product_axes());
  study.record = RecordSpec{{10, 3}, {}};
  const fs::path path = write_results(
      scratch_dir("series") / "s.h5", study, model, [](ResultWriter& writer, const Plan&) {
        std::vector<JobResult> batch{result_of(3), result_of(10), result_of(4)};
        for (JobResult* r : {&batch[0], &batch[1]}) {
          const double j = static_cast<double>(r->index);
          r->series_times = {0.0, 0.5, 1.0, 1.5};
          for (double t : r->series_times) {
            // angles (2 columns) then energy_t (1 column), as Model::series concatenates them
            r->series.insert(r->series.end(), {j + t, -(j + t), 10 * j + t});
          }
        }
        writer.write(batch);
      });
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  Hid series(H5Gopen2(file, "series", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(numeric_attribute<std::int64_t>(series, "jobs", H5T_NATIVE_INT64),
            (std::vector<std::int64_t>{3, 10}));
  EXPECT_EQ(text_attribute(series, "series"), "angles energy_t");
  EXPECT_LT(H5Lexists(series, "job_4", H5P_DEFAULT), 1);
  Hid job(H5Gopen2(series, "job_10", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(read_values<double>(job, "time", H5T_NATIVE_DOUBLE),
            (std::vector<double>{0.0, 0.5, 1.0, 1.5}));
  Hid angles(H5Dopen2(job, "angles", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(dims_of(angles), (std::vector<hsize_t>{4, 2}));
  EXPECT_EQ(text_attribute(angles, "units"), "rad");
  EXPECT_EQ(read_values<double>(job, "angles", H5T_NATIVE_DOUBLE),
            (std::vector<double>{10, -10, 10.5, -10.5, 11, -11, 11.5, -11.5}));
  EXPECT_EQ(scale_name(job, "angles", 0), "/series/job_10/time");
  EXPECT_EQ(scale_name(job, "angles", 1), "/series/job_10/angles_column");
  Hid energy(H5Dopen2(job, "energy_t", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(dims_of(energy), std::vector<hsize_t>{4});
  EXPECT_EQ(text_attribute(energy, "units"), "J");
  EXPECT_EQ(read_values<double>(job, "energy_t", H5T_NATIVE_DOUBLE),
            (std::vector<double>{100, 100.5, 101, 101.5}));
}

// ---- summary -----------------------------------------------------------------------------

TEST_F(StoreTest, SummaryReportsStudyAxesObservablesStatusAndThreshold) {
  const Study study = probe_study(Combine::product, product_axes());
  const auto fill = [](ResultWriter& writer, const Plan& plan) {
    for (const auto& batch : shuffled_batches(plan.job_count(), 5)) writer.write(batch);
    writer.write_threshold(point_threshold());
    writer.write_provenance(provenance("node7"));
  };
  const fs::path path = write_results(scratch_dir("summary") / "out.h5", study, model, fill);
  const std::string summary = summarize_results(path.string());
  std::cerr << summary;
  const auto has = [&](const std::string& line) {
    EXPECT_NE(summary.find(line), std::string::npos) << "missing: " << line;
  };
  has("study:       probe_product (sha256 " + sha256_hex(study.text) + ")\n");
  has("model:       probe\n");
  has("description: " + study.description + "\n");
  has("jobs:        60 (product of 3 axes)\n");
  has("  kappa: 3 values in [0.02, 0.04] N m/rad\n");
  has("  I: 4 values in [0.001, 0.004] kg m^2\n");
  has("  Gamma: 5 values in [0.01, 0.05] N m s/rad\n");
  // amplitude 1000 + j/2 over the 57 written jobs (0..58 written, 59 not).
  has("  amplitude [rad]: 57 finite, in [1000, 1029]\n");
  has("  frequency [rad/s]: 57 finite, in [-7.25, 0]\n");
  // Jobs 0, 11, 22, 33, 44, 55 hit max_steps; 7, 31, 59 were never written.
  has("status: not_run 3, ok 51, too_many_steps 6\n");
  has("threshold:   kappa_a by growth_rate (NLOPT_LN_COBYLA): kappa_a* = 0.01 N m/rad\n");
  has("Hopf bifurcation at 1 point(s), frequency 6.9282 rad/s\n");
  has("provenance:  tester@node7, 2024-01-01T00:00:00Z to 2024-01-01T00:01:00Z, 4 threads\n");
}

TEST_F(StoreTest, SummaryOfAThresholdCurveAndOfAMissedCrossing) {
  const fs::path dir = scratch_dir("summary_threshold");
  const Study study = probe_study(Combine::product, product_axes());
  write_results(dir / "curve.h5", study, model, [](ResultWriter& writer, const Plan&) {
    writer.write_threshold(curve_threshold());
  });
  const std::string curve = summarize_results((dir / "curve.h5").string());
  // Ranges over the found points only, and what was not found, counted and explained.
  EXPECT_NE(curve.find("threshold:   kappa_a by growth_rate (NLOPT_LN_COBYLA): 2 of 3 points "
                       "found (1 not found), kappa_a* in [0.01, 0.02] N m/rad\n"
                       "             first not found: point 2 (row-major over the curve axes): "
                       "no sign change in [0, 0.05]\n"),
            std::string::npos)
      << curve;
  EXPECT_NE(curve.find("Hopf bifurcation at 2 point(s), frequency 6.9282 rad/s\n"),
            std::string::npos)
      << curve;
  EXPECT_NE(curve.find("status: not_run 60\n"), std::string::npos) << curve;

  write_results(dir / "missed.h5", study, model, [](ResultWriter& writer, const Plan&) {
    ThresholdResult t = point_threshold();
    t.points[0] = curve_threshold().points[2];  // the point without a crossing
    writer.write_threshold(t);
  });
  const std::string missed = summarize_results((dir / "missed.h5").string());
  EXPECT_NE(missed.find("(NLOPT_LN_COBYLA): not found: no sign change in [0, 0.05]\n"),
            std::string::npos)
      << missed;
  EXPECT_EQ(missed.find("Hopf"), std::string::npos) << missed;
}

TEST_F(StoreTest, SummaryRefusesWhatIsNotAResultsFile) {
  const fs::path dir = scratch_dir("not_results");
  const auto message_of_summary = [](const fs::path& p) -> std::string {
    try {
      summarize_results(p.string());
    } catch (const StoreError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message_of_summary(dir / "absent.h5")
                .find("'" + (dir / "absent.h5").string() + "': no such file"),
            std::string::npos);
  std::ofstream(dir / "text.h5") << "not hdf5";
  EXPECT_NE(message_of_summary(dir / "text.h5").find("not an HDF5 file"), std::string::npos);
  {
    Hid other(H5Fcreate((dir / "other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
              H5Fclose);
  }
  EXPECT_NE(message_of_summary(dir / "other.h5").find("not an oddsweep results file"),
            std::string::npos);
}

// The failures by kind that `run` prints and `info` shows: messages that differ only in their
// numbers are one kind, shown by its lowest job's message (cut at 300 characters, and at a
// NUL as the file keeps it), kinds in the order of their first jobs, ten at most.
TEST(FailureReport, GroupsMessagesByKindInTheOrderOfTheirFirstJobs) {
  EXPECT_EQ(failure_report({}), "");
  std::unordered_map<std::uint64_t, std::string> failed;
  failed[7] = "max_steps reached at t = 3.25 s";
  failed[4] = "max_steps reached at t = 1.5 s";
  failed[2] = std::string(301, 'x');
  failed[9] = std::string("model threw\0 at step 12", 24);
  for (std::uint64_t k = 0; k < 10; ++k) failed[100 + k] = "kind " + std::string(k + 1, 'a');
  std::string expected =
      "14 failed job(s), 13 kind(s) of failure:\n"
      "  1 x (first: job 2): " +
      std::string(300, 'x') +
      "...\n"
      "  2 x (first: job 4): max_steps reached at t = 1.5 s\n"
      "  1 x (first: job 9): model threw\n";
  for (std::uint64_t k = 0; k < 7; ++k) {
    expected += "  1 x (first: job " + std::to_string(100 + k) + "): kind " +
                std::string(k + 1, 'a') + "\n";
  }
  expected += "  ... and 3 more (the file's /message has every job's)\n";
  EXPECT_EQ(failure_report(failed), expected);
}

}  // namespace
}  // namespace oddsweep
