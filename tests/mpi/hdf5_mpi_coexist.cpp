// Issue 18's groundwork: can the MPI build of HDF5 (for parallel checkpoints) and VTK's IO
// modules, which Debian links against the serial HDF5, live in one process? Debian versions
// the two libraries' symbols apart (HDF5_MPI_1.8.7, HDF5_SERIAL_1.8.7), so each caller binds
// to its own. Every rank writes its slice of one dataset collectively through MPI-IO and marks
// the file as VTKHDF; VTK's reader (the serial library) then recognises it, and rank 0 reads
// the data back through the parallel library. Exit 0 only if all of that holds.
#include <hdf5.h>
#include <mpi.h>
#include <vtkHDFReader.h>
#include <vtkNew.h>

#include <cstdio>
#include <vector>

namespace {

void write_attribute(hid_t group, const char* name, hid_t type, hsize_t count, const void* data) {
  hid_t space = H5Screate_simple(1, &count, nullptr);
  hid_t attribute = H5Acreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attribute, type, data);
  H5Aclose(attribute);
  H5Sclose(space);
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const char* path = argc > 1 ? argv[1] : "hdf5_mpi_coexist.h5";
  constexpr hsize_t per_rank = 1000;

  hid_t access = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fapl_mpio(access, MPI_COMM_WORLD, MPI_INFO_NULL);
  hid_t file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, access);
  hid_t group = H5Gcreate2(file, "VTKHDF", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const int version[2] = {1, 0};
  write_attribute(group, "Version", H5T_NATIVE_INT, 2, version);
  hid_t text = H5Tcopy(H5T_C_S1);
  H5Tset_size(text, 10);  // with its terminating zero
  write_attribute(group, "Type", text, 1, "ImageData");
  H5Tclose(text);
  // A 2 x 1 x 1 image: what VTK's reader checks before it accepts the file.
  const int extent[6] = {0, 1, 0, 0, 0, 0};
  const double origin[3] = {0.0, 0.0, 0.0}, spacing[3] = {1.0, 1.0, 1.0};
  const double direction[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  write_attribute(group, "WholeExtent", H5T_NATIVE_INT, 6, extent);
  write_attribute(group, "Origin", H5T_NATIVE_DOUBLE, 3, origin);
  write_attribute(group, "Spacing", H5T_NATIVE_DOUBLE, 3, spacing);
  write_attribute(group, "Direction", H5T_NATIVE_DOUBLE, 9, direction);
  const hsize_t total = per_rank * static_cast<hsize_t>(size);
  hid_t space = H5Screate_simple(1, &total, nullptr);
  hid_t data =
      H5Dcreate2(group, "x", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t start = per_rank * static_cast<hsize_t>(rank), count = per_rank;
  H5Sselect_hyperslab(space, H5S_SELECT_SET, &start, nullptr, &count, nullptr);
  hid_t memory = H5Screate_simple(1, &count, nullptr);
  std::vector<double> values(per_rank);
  for (hsize_t i = 0; i < per_rank; ++i) values[i] = static_cast<double>(start + i);
  hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
  H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE);
  const herr_t written = H5Dwrite(data, H5T_NATIVE_DOUBLE, memory, space, transfer, values.data());
  H5Pclose(transfer);
  H5Sclose(memory);
  H5Sclose(space);
  H5Dclose(data);
  H5Gclose(group);
  H5Fclose(file);
  H5Pclose(access);
  MPI_Barrier(MPI_COMM_WORLD);

  int failed = written < 0 ? 1 : 0;
  if (rank == 0) {
    vtkNew<vtkHDFReader> reader;  // opens the file through the serial library
    const int recognised = reader->CanReadFile(path);
    hid_t again = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t set = H5Dopen2(again, "VTKHDF/x", H5P_DEFAULT);
    std::vector<double> all(total, -1.0);
    const herr_t read = H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, all.data());
    H5Dclose(set);
    H5Fclose(again);
    bool same = read >= 0;
    for (hsize_t i = 0; i < total; ++i) same = same && all[i] == static_cast<double>(i);
    unsigned major = 0, minor = 0, release = 0;
    H5get_libversion(&major, &minor, &release);
    std::printf(
        "%d ranks, parallel HDF5 %u.%u.%u: collective write %s, VTK's reader (serial "
        "HDF5) recognises the file: %s, read back %s\n",
        size, major, minor, release, written >= 0 ? "ok" : "FAILED", recognised ? "yes" : "NO",
        same ? "identical" : "DIFFERENT");
    failed = failed || !recognised || !same;
  }
  MPI_Bcast(&failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return failed;
}
