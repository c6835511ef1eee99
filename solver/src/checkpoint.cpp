// HDF5 checkpoints (layout: solver/CHECKPOINT.md). Every dataset is chunked with the Fletcher32
// filter and the file uses the 1.8+ object formats, whose metadata carry checksums, so HDF5
// itself detects flipped bytes; a content checksum over everything restored catches the rest.
#include "sloshsph/checkpoint.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

namespace sloshsph {
namespace {

constexpr const char* kFormatName = "sloshsph-checkpoint";
constexpr hsize_t kChunkRows = 65536;  // the most rows in one chunk of a dataset

// ------------------------------------------------------------------ HDF5 plumbing

// The HDF5 error stack of the last failed call, as one line for an exception message.
// One line from HDF5's error stack: the system's reason where a system call failed (e.g. "No
// space left on device"), otherwise the outermost and innermost entries.
std::string hdf5_error_text() {
  std::vector<std::string> entries;
  auto walk = [](unsigned, const H5E_error2_t* error, void* data) -> herr_t {
    if (error->desc && *error->desc)
      static_cast<std::vector<std::string>*>(data)->push_back(error->desc);
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk, &entries);
  H5Eclear2(H5E_DEFAULT);
  if (entries.empty()) return "unknown HDF5 error";
  // A failed system call: HDF5 quotes the system's message inside a long description.
  const std::string quoted = "error message = '";
  for (const std::string& entry : entries) {
    const auto at = entry.find(quoted);
    if (at == std::string::npos) continue;
    const auto begin = at + quoted.size();
    return entry.substr(begin, entry.find('\'', begin) - begin);
  }
  const std::string& innermost = entries.back();
  return entries.size() == 1 ? innermost
                             : entries.front() + "; " + innermost.substr(0, innermost.find('\n'));
}

// Closes an HDF5 identifier with the matching close function when it goes out of scope.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    std::swap(id_, other.id_);
    std::swap(closer_, other.closer_);
    return *this;
  }
  ~Handle() {
    if (id_ >= 0 && closer_) closer_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes now and reports failure (a file's close is where buffered writes hit the disk).
  bool close() {
    const hid_t id = std::exchange(id_, H5I_INVALID_HID);
    return id < 0 || !closer_ || closer_(id) >= 0;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Silences HDF5's automatic printing of error stacks; failures become exceptions instead.
class QuietHdf5Errors {
 public:
  QuietHdf5Errors() {
    // Every file is closed before we return, so HDF5's exit-time cleanup has nothing to do;
    // after a rejected file with a damaged object header (HDF5 1.10) it would only print
    // "infinite loop closing library". Has effect only before the library initialises.
    H5dont_atexit();
    H5Eget_auto2(H5E_DEFAULT, &function_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, function_, data_); }
  QuietHdf5Errors(const QuietHdf5Errors&) = delete;
  QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

 private:
  H5E_auto2_t function_ = nullptr;
  void* data_ = nullptr;
};

template <class T>
hid_t memory_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
  if constexpr (std::is_same_v<T, std::uint64_t>) return H5T_NATIVE_UINT64;
  if constexpr (std::is_same_v<T, std::int32_t>) return H5T_NATIVE_INT32;
  if constexpr (std::is_same_v<T, std::uint8_t>) return H5T_NATIVE_UINT8;
}

template <class T>
hid_t file_type() {
  if constexpr (std::is_same_v<T, double>) return H5T_IEEE_F64LE;
  if constexpr (std::is_same_v<T, std::int64_t>) return H5T_STD_I64LE;
  if constexpr (std::is_same_v<T, std::uint64_t>) return H5T_STD_U64LE;
  if constexpr (std::is_same_v<T, std::int32_t>) return H5T_STD_I32LE;
  if constexpr (std::is_same_v<T, std::uint8_t>) return H5T_STD_U8LE;
}

// 64-bit FNV-1a over everything a checkpoint restores, in a fixed order.
class ContentChecksum {
 public:
  void add(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) hash_ = (hash_ ^ p[i]) * 1099511628211ull;
  }
  template <class T>
  void add_value(const T& value) {
    add(&value, sizeof(T));
  }
  void add_text(const std::string& text) {
    add_value(text.size());
    add(text.data(), text.size());
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 14695981039346656037ull;
};

class Writer {
 public:
  explicit Writer(hid_t file) : file_(file) {}

  Handle group(const std::string& name) {
    Handle g(H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    check(g.valid(), "create group " + name);
    return g;
  }

  template <class T>
  void attribute(hid_t object, const std::string& name, const T& value) {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(
        H5Acreate2(object, name.c_str(), file_type<T>(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose);
    check(attr.valid() && H5Awrite(attr.get(), memory_type<T>(), &value) >= 0,
          "write attribute " + name);
  }

  void text_attribute(hid_t object, const std::string& name, const std::string& value) {
    Handle type = string_type(value.size());
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose);
    check(attr.valid() && H5Awrite(attr.get(), type.get(), value.c_str()) >= 0,
          "write attribute " + name);
  }

  // rows x columns values (columns 1: a 1-D dataset), chunked with a Fletcher32 checksum.
  template <class T>
  void array(hid_t group, const std::string& name, const T* data, std::size_t rows,
             std::size_t columns, const std::string& units, const std::string& description) {
    const hsize_t dims[2] = {rows, columns};
    const int rank = columns == 1 ? 1 : 2;
    Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
    Handle dataset = create_dataset(group, name, file_type<T>(), space.get(), rank, dims);
    if (rows > 0) {
      check(H5Dwrite(dataset.get(), memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0,
            "write " + name);
    }
    text_attribute(dataset.get(), "units", units);
    text_attribute(dataset.get(), "description", description);
  }

  // A JSON document as a one-element fixed-length string dataset (h5dump prints it whole).
  void text(hid_t group, const std::string& name, const std::string& value,
            const std::string& description) {
    Handle type = string_type(value.size());
    const hsize_t dims[1] = {1};
    Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose);
    Handle dataset = create_dataset(group, name, type.get(), space.get(), 1, dims);
    check(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, value.c_str()) >= 0,
          "write " + name);
    text_attribute(dataset.get(), "description", description);
  }

  static void check(bool ok, const std::string& what) {
    if (!ok) throw CheckpointError("cannot " + what + ": " + hdf5_error_text());
  }

 private:
  static Handle string_type(std::size_t length) {
    Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), std::max<std::size_t>(length, 1) + 1);
    H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    return type;
  }

  Handle create_dataset(hid_t group, const std::string& name, hid_t type, hid_t space, int rank,
                        const hsize_t* dims) {
    Handle properties(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (dims[0] > 0) {
      // Chunks of at most 64 Ki rows keep the checksums local and each chunk well under 4 GiB.
      const hsize_t chunk[2] = {std::min<hsize_t>(dims[0], kChunkRows), rank == 2 ? dims[1] : 1};
      H5Pset_chunk(properties.get(), rank, chunk);
      H5Pset_fletcher32(properties.get());
    }
    Handle dataset(
        H5Dcreate2(group, name.c_str(), type, space, H5P_DEFAULT, properties.get(), H5P_DEFAULT),
        H5Dclose);
    check(dataset.valid(), "create dataset " + name);
    return dataset;
  }

  hid_t file_;
};

std::string dataset_path(const std::string& group_name, const std::string& name) {
  return (group_name.empty() ? "/" : "/" + group_name + "/") + name;
}

class Reader {
 public:
  // file_bytes bounds what the file's own headers may claim: a corrupted size or row count
  // is refused before anything of that size is allocated or read into.
  Reader(hid_t file, std::string file_name, std::uintmax_t file_bytes)
      : file_(file), file_name_(std::move(file_name)), file_bytes_(file_bytes) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw CheckpointError("checkpoint " + file_name_ + ": " + what);
  }
  [[noreturn]] void corrupted(const std::string& what) const {
    fail(what + " (the file is corrupted or truncated: " + hdf5_error_text() + ")");
  }

  bool exists(hid_t location, const std::string& name) const {
    return H5Lexists(location, name.c_str(), H5P_DEFAULT) > 0;
  }

  Handle group(const std::string& name) const {
    if (!exists(file_, name)) fail("has no group /" + name + " (not a sloshsph checkpoint?)");
    Handle g(H5Gopen2(file_, name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.valid()) corrupted("cannot open group /" + name);
    return g;
  }

  template <class T>
  T attribute(hid_t object, const std::string& name, const std::string& where) const {
    if (H5Aexists(object, name.c_str()) <= 0) fail(where + " has no attribute " + name);
    Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
    if (!attr.valid()) corrupted("cannot open attribute " + where + "/" + name);
    single_element(H5Aget_space(attr.get()), where + "/" + name);
    T value{};
    if (H5Aread(attr.get(), memory_type<T>(), &value) < 0) {
      corrupted("cannot read attribute " + where + "/" + name);
    }
    return value;
  }

  std::string text_attribute(hid_t object, const std::string& name,
                             const std::string& where) const {
    if (H5Aexists(object, name.c_str()) <= 0) fail(where + " has no attribute " + name);
    Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
    if (!attr.valid()) corrupted("cannot open attribute " + where + "/" + name);
    Handle type(H5Aget_type(attr.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0) {
      fail(where + "/" + name + " is not a fixed-length string");
    }
    single_element(H5Aget_space(attr.get()), where + "/" + name);
    std::string value(bounded_size(H5Tget_size(type.get()), where + "/" + name), '\0');
    if (H5Aread(attr.get(), type.get(), value.data()) < 0)
      corrupted("cannot read attribute " + where + "/" + name);
    value.resize(std::strlen(value.c_str()));
    return value;
  }

  // The writer stores every non-empty dataset in chunks (of at most kChunkRows rows) with
  // Fletcher-32 checksums. Any other layout is a damaged layout message, and HDF5 1.10.8 reads
  // past its own buffer on some (a compact layout shorter than the dataspace, found by
  // fuzz_checkpoint): refuse it before reading.
  void expect_written_layout(hid_t dataset, const std::string& path, int rank,
                             const hsize_t* dims) const {
    Handle properties(H5Dget_create_plist(dataset), H5Pclose);
    if (!properties.valid() || H5Pget_layout(properties.get()) != H5D_CHUNKED)
      fail("dataset " + path + " is not stored in chunks (corrupted)");
    hsize_t chunk[2] = {0, 0};
    bool chunks_ok = H5Pget_chunk(properties.get(), 2, chunk) == rank;
    for (int d = 0; d < rank; ++d) chunks_ok = chunks_ok && chunk[d] >= 1 && chunk[d] <= dims[d];
    if (!chunks_ok || chunk[0] > kChunkRows)
      fail("dataset " + path + " has chunks of an unexpected shape (corrupted)");
    bool checksummed = false;
    const int filters = H5Pget_nfilters(properties.get());
    for (int f = 0; f < filters; ++f) {
      unsigned flags = 0;
      std::size_t count = 0;
      checksummed =
          checksummed || H5Pget_filter2(properties.get(), static_cast<unsigned>(f), &flags, &count,
                                        nullptr, 0, nullptr, nullptr) == H5Z_FILTER_FLETCHER32;
    }
    if (filters != 1 || !checksummed)
      fail("dataset " + path + " lacks its Fletcher-32 checksums (corrupted)");
    // Each chunk is stored whole, with its 4-byte checksum: a chunk index that records a
    // shorter chunk made HDF5 1.10.8 copy past the chunk it had read (fuzz_checkpoint).
    Handle type(H5Dget_type(dataset), H5Tclose);
    const hsize_t chunk_bytes = (rank == 2 ? chunk[0] * chunk[1] : chunk[0]) *
                                    static_cast<hsize_t>(H5Tget_size(type.get())) +
                                4;
    hsize_t chunks = 1;
    for (int d = 0; d < rank; ++d) chunks *= (dims[d] + chunk[d] - 1) / chunk[d];
    if (H5Dget_storage_size(dataset) != chunks * chunk_bytes)
      fail("dataset " + path + " stores " + std::to_string(H5Dget_storage_size(dataset)) +
           " bytes, its chunks take " + std::to_string(chunks * chunk_bytes) + " (corrupted)");
  }

  // Reads group/name into out, which must hold rows x columns values.
  template <class T>
  void array(hid_t group, const std::string& group_name, const std::string& name, T* out,
             std::size_t rows, std::size_t columns) const {
    const std::string path = dataset_path(group_name, name);
    if (!exists(group, name)) fail("has no dataset " + path);
    Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!dataset.valid()) corrupted("cannot open dataset " + path);
    Handle space(H5Dget_space(dataset.get()), H5Sclose);
    hsize_t dims[2] = {0, 0};
    const int rank = H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    const bool shape_ok = columns == 1 ? (rank == 1 && dims[0] == rows)
                                       : (rank == 2 && dims[0] == rows && dims[1] == columns);
    if (!shape_ok) {
      fail("dataset " + path + " has shape " + std::to_string(dims[0]) +
           (rank == 2 ? " x " + std::to_string(dims[1]) : "") + ", expected " +
           std::to_string(rows) + (columns == 1 ? "" : " x " + std::to_string(columns)));
    }
    if (rows == 0) return;
    expect_written_layout(dataset.get(), path, rank, dims);
    if (H5Dread(dataset.get(), memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
      corrupted("cannot read dataset " + path);
    }
  }

  // The rows of group/name, each row_bytes in the file.
  std::size_t rows(hid_t group, const std::string& group_name, const std::string& name,
                   std::size_t row_bytes) const {
    const std::string path = dataset_path(group_name, name);
    if (!exists(group, name)) fail("has no dataset " + path);
    Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!dataset.valid()) corrupted("cannot open dataset " + path);
    Handle space(H5Dget_space(dataset.get()), H5Sclose);
    hsize_t dims[2] = {0, 0};
    if (H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 1)
      corrupted("cannot read the shape of " + path);
    if (dims[0] > file_bytes_ / row_bytes) {
      fail(path + " claims " + std::to_string(dims[0]) + " rows, more than the file's " +
           std::to_string(file_bytes_) + " bytes hold (corrupted)");
    }
    return static_cast<std::size_t>(dims[0]);
  }

  std::string text(hid_t group, const std::string& group_name, const std::string& name) const {
    const std::string path = dataset_path(group_name, name);
    if (!exists(group, name)) fail("has no dataset " + path);
    Handle dataset(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!dataset.valid()) corrupted("cannot open dataset " + path);
    Handle type(H5Dget_type(dataset.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0) {
      fail(path + " is not a fixed-length string");
    }
    single_element(H5Dget_space(dataset.get()), path);
    const hsize_t one_element[1] = {1};
    expect_written_layout(dataset.get(), path, 1, one_element);
    std::string value(bounded_size(H5Tget_size(type.get()), path), '\0');
    if (H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, value.data()) < 0) {
      corrupted("cannot read dataset " + path);
    }
    value.resize(std::strlen(value.c_str()));
    return value;
  }

  Json json(hid_t group, const std::string& group_name, const std::string& name) const {
    const std::string text_value = text(group, group_name, name);
    try {
      return Json::parse(text_value);
    } catch (const Json::exception& e) {
      fail(dataset_path(group_name, name) + " is not valid JSON (" + e.what() + ")");
    }
  }

 private:
  // A value read into one element must be stored as one: HDF5 writes every stored element.
  void single_element(hid_t space_id, const std::string& what) const {
    Handle space(space_id, H5Sclose);
    if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1)
      fail(what + " is not a single value (corrupted)");
  }

  std::size_t bounded_size(std::size_t bytes, const std::string& what) const {
    if (bytes == 0 || bytes > file_bytes_)
      fail(what + " claims " + std::to_string(bytes) + " bytes in a file of " +
           std::to_string(file_bytes_) + " (corrupted)");
    return bytes;
  }

  hid_t file_;
  std::string file_name_;
  std::uintmax_t file_bytes_;
};

// ------------------------------------------------------------------ particle sets

struct ArraySpec {
  const char* name;
  const char* units;
  const char* description;
};

constexpr ArraySpec kPosition{"position", "m", "x, y in the tank frame"};
constexpr ArraySpec kVelocity{"velocity", "m/s", "velocity in the tank frame"};
constexpr ArraySpec kDensity{"density", "kg/m^3", "density"};
constexpr ArraySpec kPressure{"pressure", "Pa", "pressure from the equation of state"};
constexpr ArraySpec kMass{"mass", "kg/m", "mass per unit depth"};
constexpr ArraySpec kKind{"kind", "1", "0 fluid, 1 wall"};
constexpr ArraySpec kOrigin{"origin", "1", "compartment the particle started in, -1 none"};
constexpr ArraySpec kSegment{"segment", "1", "skin segment of a wall particle, -1 none"};
constexpr ArraySpec kId{"id", "1", "stable particle id"};
constexpr ArraySpec kAcceleration{"acceleration", "m/s^2",
                                  "acceleration from the last rate evaluation"};
constexpr ArraySpec kDensityRate{"density_rate", "kg/(m^3 s)",
                                 "density rate from the last evaluation"};
constexpr ArraySpec kWallForce{"wall_force", "N/m",
                               "force per unit depth the fluid exerted on a wall particle"};
constexpr ArraySpec kNormal{"normal", "1", "wall-normal unit vector into the fluid"};

template <int Dim>
void write_particles(Writer& w, Handle& group, const ParticleSet<Dim>& set, ContentChecksum& sum) {
  const std::size_t n = set.size();
  w.attribute(group.get(), "count", static_cast<std::uint64_t>(n));
  auto vectors = [&](const ArraySpec& spec, const std::vector<Vec<Dim>>& v) {
    const double* data = n ? v.data()->data() : nullptr;
    w.array(group.get(), spec.name, data, n, Dim, spec.units, spec.description);
    sum.add(data, n * Dim * sizeof(double));
  };
  auto scalars = [&](const ArraySpec& spec, const auto& v) {
    w.array(group.get(), spec.name, v.data(), n, 1, spec.units, spec.description);
    sum.add(v.data(), n * sizeof(v[0]));
  };
  vectors(kPosition, set.position);
  vectors(kVelocity, set.velocity);
  scalars(kDensity, set.density);
  scalars(kPressure, set.pressure);
  scalars(kMass, set.mass);
  std::vector<std::uint8_t> kind(n);
  for (std::size_t i = 0; i < n; ++i) kind[i] = static_cast<std::uint8_t>(set.kind[i]);
  scalars(kKind, kind);
  scalars(kOrigin, set.origin);
  scalars(kSegment, set.segment);
  scalars(kId, set.id);
  vectors(kAcceleration, set.acceleration);
  scalars(kDensityRate, set.density_rate);
  vectors(kWallForce, set.wall_force);
  vectors(kNormal, set.normal);
}

template <int Dim>
void read_particles(const Reader& r, const std::string& name, ParticleSet<Dim>& set,
                    ContentChecksum& sum) {
  Handle group = r.group(name);
  const auto count = r.attribute<std::uint64_t>(group.get(), "count", "/" + name);
  const std::size_t n = r.rows(group.get(), name, kPosition.name, Dim * sizeof(double));
  if (n != count)
    r.fail("/" + name + " says count " + std::to_string(count) + " but holds " + std::to_string(n));
  set.resize(n);
  auto vectors = [&](const ArraySpec& spec, std::vector<Vec<Dim>>& v) {
    double* data = n ? v.data()->data() : nullptr;
    r.array(group.get(), name, spec.name, data, n, Dim);
    sum.add(data, n * Dim * sizeof(double));
  };
  auto scalars = [&](const ArraySpec& spec, auto& v) {
    r.array(group.get(), name, spec.name, v.data(), n, 1);
    sum.add(v.data(), n * sizeof(v[0]));
  };
  vectors(kPosition, set.position);
  vectors(kVelocity, set.velocity);
  scalars(kDensity, set.density);
  scalars(kPressure, set.pressure);
  scalars(kMass, set.mass);
  std::vector<std::uint8_t> kind(n);
  scalars(kKind, kind);
  for (std::size_t i = 0; i < n; ++i) {
    if (kind[i] > 1)
      r.fail("/" + name + "/kind holds " + std::to_string(kind[i]) + ", expected 0 or 1");
    set.kind[i] = static_cast<ParticleKind>(kind[i]);
  }
  scalars(kOrigin, set.origin);
  scalars(kSegment, set.segment);
  scalars(kId, set.id);
  vectors(kAcceleration, set.acceleration);
  scalars(kDensityRate, set.density_rate);
  vectors(kWallForce, set.wall_force);
  vectors(kNormal, set.normal);
}

// ------------------------------------------------------------------ run state

// Every scalar of /run, once: its attribute name and the field it is written from and read
// into. Writing, the checksum and reading all walk this list (in this order, which is the
// checksum's), so a field cannot be added to one of them and missed by another.
template <class Snapshot, class Visit>
void visit_run_scalars(Snapshot& s, Visit&& visit) {
  visit("time", s.state.time);
  visit("step", s.state.step);
  visit("dt", s.state.dt);
  visit("max_compression", s.state.max_compression);
  visit("min_dt", s.state.min_dt);
  visit("max_speed", s.state.max_speed);
  visit("sound_speed", s.state.sound_speed);
  visit("phase_index", s.phase_index);
  visit("phase_started", s.phase_started);
  visit("next_checkpoint_time", s.next_checkpoint_time);
  visit("wall_seconds", s.wall_seconds);
  visit("steps_run", s.steps_run);
  visit("phase_name", s.phase_name);
}

// How a scalar field is stored: bool as a byte, size_t as 64 bits, numbers as they are.
template <class T>
auto stored_value(const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return static_cast<std::uint8_t>(value);
  } else if constexpr (std::is_same_v<T, std::size_t>) {
    return static_cast<std::uint64_t>(value);
  } else {
    return value;
  }
}

template <class Snapshot>
void add_scalars_to_checksum(const Snapshot& s, ContentChecksum& sum) {
  visit_run_scalars(s, [&](const char*, const auto& value) {
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, std::string>) {
      sum.add_text(value);
    } else {
      sum.add_value(stored_value(value));
    }
  });
}

Json reports_json(const std::vector<PhaseReport>& reports) {
  Json out = Json::array();
  for (const auto& r : reports)
    out.push_back({{"name", r.name},
                   {"fill_fractions", r.fill_fractions},
                   {"wall_seconds_at_end", r.wall_seconds_at_end},
                   {"steps_at_end", r.steps_at_end}});
  return out;
}

// fsync, so that a checkpoint that was renamed into place is on the disk; CheckpointError
// naming the file and the system's reason when it fails.
void sync_file(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  int error = fd < 0 ? errno : 0;
  if (fd >= 0 && ::fsync(fd) != 0) error = errno;
  if (fd >= 0) ::close(fd);
  if (error != 0)
    throw CheckpointError("cannot sync " + path.string() + ": " + std::strerror(error));
}

// Lines describing where two JSON values differ, with JSON paths.
void json_differences(const Json& checkpoint, const Json& current, const std::string& path,
                      std::vector<std::string>& out) {
  if (checkpoint.is_object() && current.is_object()) {
    std::set<std::string> keys;
    for (const auto& [key, value] : checkpoint.items()) keys.insert(key);
    for (const auto& [key, value] : current.items()) keys.insert(key);
    for (const auto& key : keys) {
      const std::string child = path + "/" + key;
      if (!checkpoint.contains(key)) {
        out.push_back(child + ": not in the checkpoint's case, case " + current[key].dump());
      } else if (!current.contains(key)) {
        out.push_back(child + ": checkpoint " + checkpoint[key].dump() + ", not in the case");
      } else {
        json_differences(checkpoint[key], current[key], child, out);
      }
    }
    return;
  }
  if (checkpoint != current)
    out.push_back(path + ": checkpoint " + checkpoint.dump() + ", case " + current.dump());
}

const Json& member(const Json& object, const std::string& key) {
  static const Json null_value;
  return object.is_object() && object.contains(key) ? object[key] : null_value;
}

}  // namespace

template <int Dim>
void write_checkpoint(const std::filesystem::path& file, const BasicRunSnapshot<Dim>& snapshot) {
  QuietHdf5Errors quiet;
  std::filesystem::path temporary = file;
  temporary += ".tmp-" + std::to_string(::getpid());
  try {
    Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // 1.8+ object headers and superblock v2 carry checksums on all metadata.
    H5Pset_libver_bounds(access.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST);
    Handle h5(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get()), H5Fclose);
    Writer::check(h5.valid(), "create " + temporary.string());
    Writer w(h5.get());
    ContentChecksum sum;

    const hid_t root = h5.get();
    w.text_attribute(root, "format", kFormatName);
    w.attribute(root, "format_version", static_cast<std::int64_t>(snapshot.format_version));
    w.text_attribute(root, "case_name",
                     member(snapshot.resolved_case, "name").is_string()
                         ? member(snapshot.resolved_case, "name").template get<std::string>()
                         : std::string());
    const std::string case_text = snapshot.resolved_case.dump();
    w.text(root, "case", case_text, "the resolved case (JSON) the run was started from");
    sum.add_text(case_text);

    Handle fluid = w.group("fluid");
    write_particles(w, fluid, snapshot.state.fluid, sum);
    Handle walls = w.group("walls");
    write_particles(w, walls, snapshot.state.walls, sum);

    Handle run = w.group("run");
    const hid_t g = run.get();
    visit_run_scalars(snapshot, [&](const char* name, const auto& value) {
      if constexpr (std::is_same_v<std::decay_t<decltype(value)>, std::string>) {
        w.text_attribute(g, name, value);
      } else {
        w.attribute(g, name, stored_value(value));
      }
    });
    w.text_attribute(g, "time_units", "s (phase clock)");
    add_scalars_to_checksum(snapshot, sum);

    const std::string reports = reports_json(snapshot.reports).dump();
    w.text(g, "phase_reports", reports,
           "finished phases: name and fill fraction per compartment (JSON)");
    sum.add_text(reports);
    const std::string analyzers = snapshot.analyzers.dump();
    w.text(g, "analyzers", analyzers, "analyzer state by key (JSON)");
    sum.add_text(analyzers);
    const std::size_t triggers = snapshot.observer_triggers.size();
    std::vector<double> trigger_start(triggers);
    std::vector<std::int64_t> trigger_fired(triggers);
    for (std::size_t i = 0; i < triggers; ++i) {
      trigger_start[i] = snapshot.observer_triggers[i].start;
      trigger_fired[i] = snapshot.observer_triggers[i].fired;
    }
    w.array(g, "observer_trigger_start", trigger_start.data(), triggers, 1, "s",
            "phase time each observer trigger counts from");
    w.array(g, "observer_trigger_fired", trigger_fired.data(), triggers, 1, "1",
            "times each trigger has fired");
    sum.add(trigger_start.data(), triggers * sizeof(double));
    sum.add(trigger_fired.data(), triggers * sizeof(std::int64_t));

    w.attribute(root, "content_checksum", sum.value());
    w.text_attribute(root, "content_checksum_algorithm",
                     "FNV-1a 64 over the restored values (see CHECKPOINT.md)");
    run = Handle();
    fluid = Handle();
    walls = Handle();
    Writer::check(h5.close(), "finish writing " + temporary.string());
    sync_file(temporary, O_RDONLY);
    std::error_code error;
    std::filesystem::rename(temporary, file, error);
    if (error)
      throw CheckpointError("cannot rename " + temporary.string() + " to " + file.string() + ": " +
                            error.message());
    sync_file(file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path(),
              O_RDONLY | O_DIRECTORY);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

namespace {
// Opens a checkpoint read-only, or throws CheckpointError saying why it cannot be read.
Handle open_for_reading(const std::filesystem::path& file) {
  const std::string name = file.string();
  if (!std::filesystem::is_regular_file(file))
    throw CheckpointError("checkpoint " + name + ": no such file");
  if (H5Fis_hdf5(name.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw CheckpointError("checkpoint " + name + ": not an HDF5 file, or truncated or corrupted");
  }
  Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // Closing the file closes whatever a failed read left open inside the library.
  H5Pset_fclose_degree(access.get(), H5F_CLOSE_STRONG);
  Handle h5(H5Fopen(name.c_str(), H5F_ACC_RDONLY, access.get()), H5Fclose);
  if (!h5.valid()) {
    throw CheckpointError("checkpoint " + name +
                          ": cannot open (truncated or corrupted: " + hdf5_error_text() + ")");
  }
  return h5;
}
}  // namespace

template <int Dim>
BasicRunSnapshot<Dim> read_checkpoint(const std::filesystem::path& file) {
  QuietHdf5Errors quiet;
  const std::string name = file.string();
  Handle h5 = open_for_reading(file);
  Reader r(h5.get(), name, std::filesystem::file_size(file));
  const hid_t root = h5.get();
  BasicRunSnapshot<Dim> s;
  if (H5Aexists(root, "format") <= 0 || r.text_attribute(root, "format", "/") != kFormatName) {
    r.fail("is an HDF5 file but not a sloshsph checkpoint (no format = \"" +
           std::string(kFormatName) + "\")");
  }
  const auto version = r.attribute<std::int64_t>(root, "format_version", "/");
  if (version != kCheckpointFormatVersion) {
    r.fail("format version " + std::to_string(version) + ", this sloshsph reads version " +
           std::to_string(kCheckpointFormatVersion));
  }
  s.format_version = static_cast<int>(version);
  ContentChecksum sum;
  const std::string case_text = r.text(root, "", "case");
  sum.add_text(case_text);
  try {
    s.resolved_case = Json::parse(case_text);
  } catch (const Json::exception& e) {
    r.fail(std::string("/case is not valid JSON (") + e.what() + ")");
  }
  const Json& dimension = member(s.resolved_case, "dimension");
  const int written_dimension = dimension.is_number_integer() ? dimension.get<int>() : 2;
  if (written_dimension != Dim) {
    r.fail("was written by a " + std::to_string(written_dimension) + "-D case, this run is " +
           std::to_string(Dim) + "-D");
  }
  read_particles(r, "fluid", s.state.fluid, sum);
  read_particles(r, "walls", s.state.walls, sum);

  Handle run = r.group("run");
  const hid_t g = run.get();
  visit_run_scalars(s, [&](const char* name, auto& value) {
    using Field = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<Field, std::string>) {
      value = r.text_attribute(g, name, "/run");
    } else {
      using Stored = decltype(stored_value(value));
      value = static_cast<Field>(r.attribute<Stored>(g, name, "/run"));
    }
  });
  add_scalars_to_checksum(s, sum);

  const std::string reports_text = r.text(g, "run", "phase_reports");
  sum.add_text(reports_text);
  const std::string analyzers_text = r.text(g, "run", "analyzers");
  sum.add_text(analyzers_text);
  try {
    for (const auto& report : Json::parse(reports_text)) {
      // Checkpoints written before the run-time fields existed lack them.
      s.reports.push_back({report.at("name").get<std::string>(),
                           report.at("fill_fractions").get<std::vector<double>>(),
                           report.value("wall_seconds_at_end", -1.0),
                           report.value("steps_at_end", -1LL)});
    }
    s.analyzers = Json::parse(analyzers_text);
  } catch (const Json::exception& e) {
    r.fail(std::string("/run/phase_reports or /run/analyzers is not what this sloshsph wrote (") +
           e.what() + ")");
  }
  const std::size_t triggers = r.rows(g, "run", "observer_trigger_start", sizeof(double));
  std::vector<double> trigger_start(triggers);
  std::vector<std::int64_t> trigger_fired(triggers);
  r.array(g, "run", "observer_trigger_start", trigger_start.data(), triggers, 1);
  r.array(g, "run", "observer_trigger_fired", trigger_fired.data(), triggers, 1);
  sum.add(trigger_start.data(), triggers * sizeof(double));
  sum.add(trigger_fired.data(), triggers * sizeof(std::int64_t));
  for (std::size_t i = 0; i < triggers; ++i)
    s.observer_triggers.push_back({trigger_start[i], trigger_fired[i]});

  if (r.attribute<std::uint64_t>(root, "content_checksum", "/") != sum.value()) {
    r.fail("content checksum does not match (the file is corrupted)");
  }
  return s;
}

template <int Dim>
std::vector<std::string> checkpoint_incompatibilities(const BasicRunSnapshot<Dim>& snapshot,
                                                      const Json& resolved_case,
                                                      std::size_t fluid_particles,
                                                      std::size_t wall_particles) {
  std::vector<std::string> out;
  if (snapshot.format_version != kCheckpointFormatVersion) {
    out.push_back("format version: checkpoint " + std::to_string(snapshot.format_version) +
                  ", this sloshsph " + std::to_string(kCheckpointFormatVersion));
  }
  const Json& before = snapshot.resolved_case;
  // What the particles were built from: these must agree for the state to mean the same thing.
  for (const char* section : {"fluid", "gravity", "geometry", "resolution", "fill"}) {
    json_differences(member(before, section), member(resolved_case, section),
                     std::string("/") + section, out);
  }
  // Wall strength follows the strongest gust, so only the wall layout has to agree.
  for (const char* key : {"model", "spacing_over_dx", "r0_over_dx"}) {
    json_differences(member(member(before, "walls"), key),
                     member(member(resolved_case, "walls"), key), std::string("/walls/") + key,
                     out);
  }
  if (snapshot.state.fluid.size() != fluid_particles) {
    out.push_back("fluid particles: checkpoint " + std::to_string(snapshot.state.fluid.size()) +
                  ", case " + std::to_string(fluid_particles));
  }
  if (snapshot.state.walls.size() != wall_particles) {
    out.push_back("wall particles: checkpoint " + std::to_string(snapshot.state.walls.size()) +
                  ", case " + std::to_string(wall_particles));
  }
  const Json& old_phases = member(before, "phases");
  const Json& new_phases = member(resolved_case, "phases");
  const std::size_t finished = snapshot.phase_index;
  if (!new_phases.is_array() || new_phases.size() < finished + (snapshot.phase_started ? 1 : 0)) {
    out.push_back("/phases: the checkpoint is " +
                  std::string(snapshot.phase_started ? "in" : "after") + " phase " +
                  std::to_string(finished) + " but the case has " +
                  std::to_string(new_phases.is_array() ? new_phases.size() : 0) + " phases");
    return out;
  }
  for (std::size_t p = 0; p < finished && old_phases.is_array() && p < old_phases.size(); ++p) {
    const std::string path = "/phases/" + std::to_string(p) + "/name";
    json_differences(member(old_phases[p], "name"), member(new_phases[p], "name"), path, out);
  }
  // A phase in progress continues only under the same tank motion.
  if (snapshot.phase_started && old_phases.is_array() && finished < old_phases.size()) {
    json_differences(old_phases[finished], new_phases[finished],
                     "/phases/" + std::to_string(finished), out);
  }
  return out;
}

int checkpoint_dimension(const std::filesystem::path& file) {
  QuietHdf5Errors quiet;
  const std::string name = file.string();
  Handle h5 = open_for_reading(file);
  Reader r(h5.get(), name, std::filesystem::file_size(file));
  Json resolved;
  try {
    resolved = Json::parse(r.text(h5.get(), "", "case"));
  } catch (const Json::exception& e) {
    r.fail(std::string("/case is not valid JSON (") + e.what() + ")");
  }
  const Json& dimension = member(resolved, "dimension");
  return dimension.is_number_integer() ? dimension.get<int>() : 2;
}

template void write_checkpoint<2>(const std::filesystem::path&, const BasicRunSnapshot<2>&);
template void write_checkpoint<3>(const std::filesystem::path&, const BasicRunSnapshot<3>&);
template BasicRunSnapshot<2> read_checkpoint<2>(const std::filesystem::path&);
template BasicRunSnapshot<3> read_checkpoint<3>(const std::filesystem::path&);
template std::vector<std::string> checkpoint_incompatibilities<2>(const BasicRunSnapshot<2>&,
                                                                  const Json&, std::size_t,
                                                                  std::size_t);
template std::vector<std::string> checkpoint_incompatibilities<3>(const BasicRunSnapshot<3>&,
                                                                  const Json&, std::size_t,
                                                                  std::size_t);

}  // namespace sloshsph
