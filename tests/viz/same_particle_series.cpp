// Whether two runs wrote the same particle series, as ParaView shows it: the same entries in
// their particles.pvd (times, phases), and per entry the same particles, matched by id, with
// the same points, point arrays and TimeValue, bit for bit. A run on several ranks writes
// each frame as a .pvtu over one piece per rank, its particles in slab order; a one-process
// run one .vtu in the global order: both read through VTK's generic XML reader.
// Usage: same_particle_series DIR_A DIR_B. Exit 0: the same; 1: a difference (named); 2: a
// file missing or unreadable.
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPointSet.h>
#include <vtkSmartPointer.h>
#include <vtkXMLGenericDataObjectReader.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "pvd_entries.hpp"

namespace {

using sloshsph::viz::testing::PvdEntry;

struct Difference {
  std::string what;
};

vtkSmartPointer<vtkPointSet> read_points(const std::filesystem::path& file) {
  vtkNew<vtkXMLGenericDataObjectReader> reader;
  reader->SetFileName(file.string().c_str());
  reader->Update();
  vtkPointSet* points = vtkPointSet::SafeDownCast(reader->GetOutput());
  if (!points || points->GetNumberOfPoints() == 0) throw std::runtime_error(file.string());
  return points;
}

// Every tuple of a's array named like b's, at the row of the same particle id.
void compare(vtkPointSet* a, vtkPointSet* b, const std::string& label) {
  const vtkIdType n = a->GetNumberOfPoints();
  if (b->GetNumberOfPoints() != n) {
    throw Difference{label + ": " + std::to_string(n) + " against " +
                     std::to_string(b->GetNumberOfPoints()) + " particles"};
  }
  vtkDataArray* id_a = a->GetPointData()->GetArray("id");
  vtkDataArray* id_b = b->GetPointData()->GetArray("id");
  if (!id_a || !id_b) throw Difference{label + ": no id array"};
  std::unordered_map<long long, vtkIdType> row_b;
  for (vtkIdType i = 0; i < n; ++i) row_b[static_cast<long long>(id_b->GetTuple1(i))] = i;
  vtkPointData* data_a = a->GetPointData();
  vtkPointData* data_b = b->GetPointData();
  if (data_a->GetNumberOfArrays() != data_b->GetNumberOfArrays()) {
    throw Difference{label + ": different point arrays"};
  }
  for (vtkIdType i = 0; i < n; ++i) {
    const auto found = row_b.find(static_cast<long long>(id_a->GetTuple1(i)));
    if (found == row_b.end()) throw Difference{label + ": a particle id missing"};
    const vtkIdType j = found->second;
    double pa[3], pb[3];
    a->GetPoint(i, pa);
    b->GetPoint(j, pb);
    for (int d = 0; d < 3; ++d) {
      if (pa[d] != pb[d]) throw Difference{label + ": a point differs"};
    }
    for (int k = 0; k < data_a->GetNumberOfArrays(); ++k) {
      vtkDataArray* array_a = data_a->GetArray(k);
      vtkDataArray* array_b = data_b->GetArray(array_a->GetName());
      if (!array_b || array_b->GetNumberOfComponents() != array_a->GetNumberOfComponents()) {
        throw Difference{label + ": array " + array_a->GetName() + " differs in kind"};
      }
      for (int c = 0; c < array_a->GetNumberOfComponents(); ++c) {
        if (array_a->GetComponent(i, c) != array_b->GetComponent(j, c)) {
          throw Difference{label + ": " + array_a->GetName() + " differs"};
        }
      }
    }
  }
  vtkDataArray* time_a = a->GetFieldData()->GetArray("TimeValue");
  vtkDataArray* time_b = b->GetFieldData()->GetArray("TimeValue");
  if (!time_a || !time_b || time_a->GetTuple1(0) != time_b->GetTuple1(0)) {
    throw Difference{label + ": TimeValue differs"};
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: same_particle_series DIR_A DIR_B\n");
    return 2;
  }
  const std::filesystem::path dir_a = argv[1], dir_b = argv[2];
  using sloshsph::viz::testing::pvd_entries;
  using sloshsph::viz::testing::read_text;
  const std::vector<PvdEntry> a = pvd_entries(read_text(dir_a / "particles.pvd"));
  const std::vector<PvdEntry> b = pvd_entries(read_text(dir_b / "particles.pvd"));
  try {
    if (a.empty()) throw Difference{"no entries in " + (dir_a / "particles.pvd").string()};
    if (a.size() != b.size()) {
      throw Difference{"particles.pvd: " + std::to_string(a.size()) + " against " +
                       std::to_string(b.size()) + " entries"};
    }
    for (std::size_t e = 0; e < a.size(); ++e) {
      const std::string label = a[e].file + " / " + b[e].file;
      if (a[e].time_text != b[e].time_text || a[e].phase != b[e].phase) {
        throw Difference{label + ": the index's time or phase differs"};
      }
      compare(read_points(dir_a / a[e].file), read_points(dir_b / b[e].file), label);
    }
  } catch (const Difference& d) {
    std::fprintf(stderr, "different: %s\n", d.what.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unreadable: %s\n", e.what());
    return 2;
  }
  std::printf("the same %zu frames\n", a.size());
  return 0;
}
