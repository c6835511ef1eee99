#include "sloshsph/viz/vtu_export.hpp"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "checked_write.hpp"

namespace sloshsph::viz {

namespace {
void configure(vtkXMLUnstructuredGridWriter* writer, Compressor compressor) {
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();  // raw binary, not base64
  if (compressor == Compressor::lz4) {
    writer->SetCompressorTypeToLZ4();
  } else {
    writer->SetCompressorTypeToZLib();
  }
  writer->SetCompressionLevel(1);  // zlib 1: ~2x faster than the default 5, files ~10 % larger
}

void write_or_throw(vtkXMLUnstructuredGridWriter* writer, const std::filesystem::path& file) {
  write_checked(writer, file);
}
}  // namespace

struct ParticleVtuWriter::Impl {
  vtkNew<vtkUnstructuredGrid> grid;
  vtkNew<vtkPoints> points;
  vtkNew<vtkFloatArray> velocity;
  vtkNew<vtkFloatArray> pressure;
  vtkNew<vtkFloatArray> density;
  vtkNew<vtkIntArray> compartment;
  vtkNew<vtkTypeInt64Array> id;
  vtkNew<vtkDoubleArray> time_value;
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  vtkIdType count = -1;

  void allocate(vtkIdType n);
};

void ParticleVtuWriter::Impl::allocate(vtkIdType n) {
  count = n;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(n);
  velocity->SetNumberOfTuples(n);
  pressure->SetNumberOfTuples(n);
  density->SetNumberOfTuples(n);
  compartment->SetNumberOfTuples(n);
  id->SetNumberOfTuples(n);
  // One vertex cell per particle, so every reader shows the points without a glyph filter.
  vtkNew<vtkIdTypeArray> offsets;
  vtkNew<vtkIdTypeArray> connectivity;
  offsets->SetNumberOfValues(n + 1);
  connectivity->SetNumberOfValues(n);
  for (vtkIdType i = 0; i < n; ++i) offsets->SetValue(i, i), connectivity->SetValue(i, i);
  offsets->SetValue(n, n);
  vtkNew<vtkCellArray> cells;
  cells->SetData(offsets, connectivity);
  vtkNew<vtkUnsignedCharArray> types;
  types->SetNumberOfValues(n);
  types->FillValue(VTK_VERTEX);
  grid->SetPoints(points);
  grid->SetCells(types, cells);
}

ParticleVtuWriter::ParticleVtuWriter(Compressor compressor) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.velocity->SetName("velocity");
  m.velocity->SetNumberOfComponents(3);
  m.pressure->SetName("pressure");
  m.density->SetName("density");
  m.compartment->SetName("compartment");
  m.id->SetName("id");
  m.time_value->SetName("TimeValue");  // ParaView shows this as the data set's time
  m.time_value->SetNumberOfTuples(1);
  vtkPointData* point_data = m.grid->GetPointData();
  for (vtkAbstractArray* a : std::initializer_list<vtkAbstractArray*>{
           m.velocity, m.pressure, m.density, m.compartment, m.id}) {
    point_data->AddArray(a);
  }
  point_data->SetActiveScalars("pressure");
  point_data->SetActiveVectors("velocity");
  m.grid->GetFieldData()->AddArray(m.time_value);
  m.writer->SetInputData(m.grid);
  configure(m.writer, compressor);
}

ParticleVtuWriter::~ParticleVtuWriter() = default;

void ParticleVtuWriter::write(const FrameState& state, const std::filesystem::path& file) {
  Impl& m = *impl_;
  const ParticleView& view = state.fluid;
  const auto n = static_cast<vtkIdType>(view.count);
  if (n != m.count) m.allocate(n);
  const int dim = view.dim;
  auto* xyz = static_cast<float*>(m.points->GetData()->GetVoidPointer(0));
  float* v = m.velocity->GetPointer(0);
  float* p = m.pressure->GetPointer(0);
  float* rho = m.density->GetPointer(0);
  int* origin = m.compartment->GetPointer(0);
  vtkTypeInt64* ids = m.id->GetPointer(0);
  for (vtkIdType i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      xyz[3 * i + d] = d < dim ? static_cast<float>(view.position[i * dim + d]) : 0.0f;
      v[3 * i + d] =
          d < dim && view.velocity ? static_cast<float>(view.velocity[i * dim + d]) : 0.0f;
    }
    p[i] = view.pressure ? static_cast<float>(view.pressure[i]) : 0.0f;
    rho[i] = view.density ? static_cast<float>(view.density[i]) : 0.0f;
    origin[i] = view.origin ? view.origin[i] : -1;
    ids[i] = view.id ? view.id[i] : i;
  }
  m.time_value->SetValue(0, state.time);
  // Modified() drops each array's cached range, which the header's RangeMin/RangeMax come from
  // (without it, TimeValue kept the first frame's range in every later file).
  for (vtkDataArray* a :
       std::initializer_list<vtkDataArray*>{m.points->GetData(), m.velocity, m.pressure, m.density,
                                            m.compartment, m.id, m.time_value}) {
    a->Modified();
  }
  m.points->Modified();
  write_or_throw(m.writer, file);
}

namespace {
// The XML name of an array's element type (every integer array here is signed).
std::string xml_type_name(vtkDataArray* array) {
  const bool real = array->GetDataType() == VTK_FLOAT || array->GetDataType() == VTK_DOUBLE;
  return (real ? "Float" : "Int") + std::to_string(8 * array->GetDataTypeSize());
}

std::string xml_escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}
}  // namespace

void ParticleVtuWriter::write_summary(const std::filesystem::path& file,
                                      const std::vector<std::string>& pieces) const {
  const Impl& m = *impl_;
  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"PUnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n"
         "  <PUnstructuredGrid GhostLevel=\"0\">\n";
  vtkPointData* point_data = m.grid->GetPointData();
  out << "    <PPointData Scalars=\"" << point_data->GetScalars()->GetName() << "\" Vectors=\""
      << point_data->GetVectors()->GetName() << "\">\n";
  for (int a = 0; a < point_data->GetNumberOfArrays(); ++a) {
    vtkDataArray* array = point_data->GetArray(a);
    out << "      <PDataArray type=\"" << xml_type_name(array) << "\" Name=\""
        << xml_escaped(array->GetName()) << "\" NumberOfComponents=\""
        << array->GetNumberOfComponents() << "\"/>\n";
  }
  out << "    </PPointData>\n"
         "    <PPoints>\n"
         "      <PDataArray type=\""
      << xml_type_name(m.points->GetData())
      << "\" Name=\"Points\" NumberOfComponents=\"3\"/>\n"
         "    </PPoints>\n";
  for (const std::string& piece : pieces) {
    out << "    <Piece Source=\"" << xml_escaped(piece) << "\"/>\n";
  }
  out << "  </PUnstructuredGrid>\n</VTKFile>\n";
  write_file_atomically(file, out.str());
}

void write_walls_vtu(const SceneInfo& scene, const std::filesystem::path& file) {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkIntArray> wall_index;
  wall_index->SetName("wall");
  int index = 0;
  for (const auto& polyline : scene.wall_polylines) {
    if (polyline.size() >= 2) {
      lines->InsertNextCell(static_cast<vtkIdType>(polyline.size()));
      for (const auto& q : polyline) {
        lines->InsertCellPoint(points->InsertNextPoint(q.x(), q.y(), q.z()));
      }
      wall_index->InsertNextValue(index);
    }
    ++index;
  }
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  grid->SetCells(VTK_POLY_LINE, lines);
  grid->GetCellData()->AddArray(wall_index);
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetInputData(grid);
  configure(writer, Compressor::zlib);
  write_or_throw(writer, file);
}

void PvdIndex::write(const std::filesystem::path& file) const {
  std::ostringstream out;
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
         "  <Collection>\n";
  char time[32], phase_time[32];
  for (const Entry& e : entries_) {
    std::snprintf(time, sizeof time, "%.9g", e.time);
    std::snprintf(phase_time, sizeof phase_time, "%.9g", e.phase_time);
    out << "    <DataSet timestep=\"" << time << "\" group=\"\" part=\"0\" file=\""
        << xml_escaped(e.file) << "\" phase=\"" << xml_escaped(e.phase) << "\" phase_time=\""
        << phase_time << "\"/>\n";
  }
  out << "  </Collection>\n</VTKFile>\n";
  write_file_atomically(file, out.str());
}

}  // namespace sloshsph::viz
