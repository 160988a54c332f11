// Writes HDF5 files dataset by dataset through the C API, to build the event layouts of other
// datasets (DSEC, M3ED) and broken files in tests and fuzz seeds.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace twist::test {

template <class T>
struct H5Type;
template <>
struct H5Type<std::int64_t> {
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t mem() { return H5T_NATIVE_INT64; }
};
template <>
struct H5Type<std::uint64_t> {
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t mem() { return H5T_NATIVE_UINT64; }
};
template <>
struct H5Type<std::uint32_t> {
  static hid_t file() { return H5T_STD_U32LE; }
  static hid_t mem() { return H5T_NATIVE_UINT32; }
};
template <>
struct H5Type<std::uint16_t> {
  static hid_t file() { return H5T_STD_U16LE; }
  static hid_t mem() { return H5T_NATIVE_UINT16; }
};
template <>
struct H5Type<std::uint8_t> {
  static hid_t file() { return H5T_STD_U8LE; }
  static hid_t mem() { return H5T_NATIVE_UINT8; }
};
template <>
struct H5Type<std::int8_t> {
  static hid_t file() { return H5T_STD_I8LE; }
  static hid_t mem() { return H5T_NATIVE_INT8; }
};
template <>
struct H5Type<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
};

class H5Builder {
 public:
  explicit H5Builder(const std::filesystem::path& f)
      : file_(H5Fcreate(f.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    lcpl_ = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl_, 1);
  }
  ~H5Builder() {
    H5Pclose(lcpl_);
    H5Fclose(file_);
  }
  H5Builder(const H5Builder&) = delete;
  H5Builder& operator=(const H5Builder&) = delete;

  // A 1-D dataset at `path` (parent groups made as needed), chunked as large files are.
  // `filter` > 0 adds that HDF5 filter as optional (recorded in the dataset even where this
  // libhdf5 lacks it, e.g. Blosc's 32001 as DSEC's files have it; the data then stay raw).
  template <class T>
  H5Builder& put(const std::string& path, const std::vector<T>& v, H5Z_filter_t filter = 0) {
    const hsize_t n = v.size(), chunk = 1024, maxdim = H5S_UNLIMITED;
    const hid_t s = H5Screate_simple(1, &n, &maxdim);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 1, &chunk);
    if (filter > 0) H5Pset_filter(dcpl, filter, H5Z_FLAG_OPTIONAL, 0, nullptr);
    const hid_t d = H5Dcreate2(file_, path.c_str(), H5Type<T>::file(), s, lcpl_, dcpl, H5P_DEFAULT);
    if (n) H5Dwrite(d, H5Type<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(s);
    return *this;
  }
  // A scalar dataset (DSEC's /t_offset).
  template <class T>
  H5Builder& scalar(const std::string& path, T v) {
    const hid_t s = H5Screate(H5S_SCALAR);
    const hid_t d = H5Dcreate2(file_, path.c_str(), H5Type<T>::file(), s, lcpl_, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5Type<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &v);
    H5Dclose(d);
    H5Sclose(s);
    return *this;
  }

 private:
  hid_t file_;
  hid_t lcpl_;
};

// DSEC's ms_to_idx (M3ED's ms_map_idx) of sorted times t (us): entry m is the index of the first
// event at or after m ms, for m = 0 .. last ms + 1 (a closing entry, the event count).
template <class T>
std::vector<std::uint64_t> ms_index(const std::vector<T>& t) {
  std::vector<std::uint64_t> idx;
  const std::int64_t last_ms = t.empty() ? -1 : static_cast<std::int64_t>(t.back()) / 1000;
  std::size_t i = 0;
  for (std::int64_t m = 0; m <= last_ms + 1; ++m) {
    while (i < t.size() && static_cast<std::int64_t>(t[i]) < 1000 * m) ++i;
    idx.push_back(i);
  }
  return idx;
}

}  // namespace twist::test
