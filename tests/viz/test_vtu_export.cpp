// VTU/PVD output reads back with VTK's reader, with the right points, arrays and times.
#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "sloshsph/viz/observers.hpp"
#include "test_support.hpp"

namespace sloshsph::viz {
namespace {

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct PvdEntry {
  double time;
  std::string file;
  std::string phase;
};

// The .pvd is plain XML; a regular expression over its DataSet lines is all a test needs.
std::vector<PvdEntry> parse_pvd(const std::filesystem::path& file) {
  const std::string text = read_text(file);
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(text.find("</VTKFile>"), std::string::npos);
  std::vector<PvdEntry> entries;
  const std::regex dataset(R"re(<DataSet timestep="([^"]+)"[^>]*file="([^"]+)" phase="([^"]*)")re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), dataset);
       it != std::sregex_iterator(); ++it) {
    entries.push_back({std::stod((*it)[1]), (*it)[2], (*it)[3]});
  }
  return entries;
}

TEST(VtuExport, ParticleFilesReadBackWithArraysAndTimes) {
  const auto dir = testing::scratch_dir("vtu_export");
  const SceneInfo scene = testing::make_test_scene();
  auto particles = testing::load_stored_particles();
  auto timings = std::make_shared<OutputTimings>();
  VtuObserver observer(dir, Compressor::zlib, 0.1, timings);
  observer.begin(scene);
  // Two frames of one phase, then a phase whose clock restarts at zero.
  const std::vector<std::pair<double, std::string>> frames = {
      {0.0, "settle"}, {0.1, "settle"}, {0.0, "gust"}};
  for (const auto& [time, phase] : frames) {
    particles.pressure[0] = 1000.0 + time;  // something that changes between frames
    observer.observe(testing::make_frame(particles, scene, time, phase));
  }
  EXPECT_EQ(timings->vtu_files, 3);

  const auto entries = parse_pvd(dir / "particles.pvd");
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_DOUBLE_EQ(entries[0].time, 0.0);
  EXPECT_DOUBLE_EQ(entries[1].time, 0.1);
  EXPECT_GT(entries[2].time, entries[1].time);  // run-long clock keeps increasing
  EXPECT_EQ(entries[2].phase, "gust");
  EXPECT_EQ(entries[2].file, "particles_00002.vtu");

  for (const auto& entry : entries) {
    const auto file = dir / entry.file;
    const std::string header = read_text(file).substr(0, 400);
    EXPECT_NE(header.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos) << header;
    EXPECT_NE(read_text(file).find("format=\"appended\""), std::string::npos);

    vtkNew<vtkXMLUnstructuredGridReader> reader;
    reader->SetFileName(file.string().c_str());
    reader->Update();
    vtkUnstructuredGrid* grid = reader->GetOutput();
    ASSERT_EQ(grid->GetNumberOfPoints(), static_cast<vtkIdType>(particles.origin.size()));
    EXPECT_EQ(grid->GetNumberOfCells(), grid->GetNumberOfPoints());
    vtkPointData* data = grid->GetPointData();
    ASSERT_NE(data->GetArray("velocity"), nullptr);
    EXPECT_EQ(data->GetArray("velocity")->GetNumberOfComponents(), 3);
    for (const char* name : {"pressure", "density", "compartment", "id"}) {
      ASSERT_NE(data->GetArray(name), nullptr) << name;
      EXPECT_EQ(data->GetArray(name)->GetNumberOfComponents(), 1) << name;
    }
    const vtkIdType last = grid->GetNumberOfPoints() - 1;
    double point[3];
    grid->GetPoint(last, point);
    EXPECT_NEAR(point[0], particles.position[2 * last], 1e-5);
    EXPECT_NEAR(point[1], particles.position[2 * last + 1], 1e-5);
    EXPECT_EQ(point[2], 0.0);
    EXPECT_NEAR(data->GetArray("velocity")->GetComponent(last, 0), particles.velocity[2 * last],
                1e-5);
    EXPECT_EQ(data->GetArray("velocity")->GetComponent(last, 2), 0.0);
    EXPECT_EQ(data->GetArray("compartment")->GetTuple1(last), particles.origin[last]);
    EXPECT_EQ(data->GetArray("id")->GetTuple1(last), static_cast<double>(particles.id[last]));
    EXPECT_NEAR(data->GetArray("density")->GetTuple1(5), particles.density[5], 1e-2);
    ASSERT_NE(grid->GetFieldData()->GetArray("TimeValue"), nullptr);
  }
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName((dir / "particles_00001.vtu").string().c_str());
  reader->Update();
  EXPECT_NEAR(reader->GetOutput()->GetPointData()->GetArray("pressure")->GetTuple1(0), 1000.1,
              1e-3);
  EXPECT_DOUBLE_EQ(reader->GetOutput()->GetFieldData()->GetArray("TimeValue")->GetTuple1(0), 0.1);
  // The header's range of the time is this file's, not the first frame's (a continued run
  // writes its first file fresh, and must write the same bytes as the uninterrupted run).
  const std::string second = read_text(dir / "particles_00001.vtu");
  const std::size_t time_array = second.find("Name=\"TimeValue\"");
  ASSERT_NE(time_array, std::string::npos);
  EXPECT_NE(second.substr(time_array, 200).find("RangeMin=\"0.1"), std::string::npos)
      << second.substr(time_array, 200);
}

TEST(VtuExport, WallsAreWrittenOnceAsPolyLines) {
  const auto dir = testing::scratch_dir("vtu_walls");
  const SceneInfo scene = testing::make_test_scene();
  write_walls_vtu(scene, dir / "walls.vtu");
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName((dir / "walls.vtu").string().c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  EXPECT_EQ(grid->GetNumberOfCells(), static_cast<vtkIdType>(scene.wall_polylines.size()));
  EXPECT_EQ(grid->GetNumberOfPoints(), 5 + 4 * 2);
  EXPECT_EQ(grid->GetCellType(0), VTK_POLY_LINE);
  EXPECT_NE(grid->GetCellData()->GetArray("wall"), nullptr);
}

TEST(VtuExport, Lz4CompressorIsUsedWhenAsked) {
  const auto dir = testing::scratch_dir("vtu_lz4");
  const SceneInfo scene = testing::make_test_scene();
  const auto particles = testing::load_stored_particles();
  ParticleVtuWriter writer(Compressor::lz4);
  writer.write(testing::make_frame(particles, scene, 0.5, "run"), dir / "p.vtu");
  EXPECT_NE(read_text(dir / "p.vtu").find("vtkLZ4DataCompressor"), std::string::npos);
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName((dir / "p.vtu").string().c_str());
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetNumberOfPoints(),
            static_cast<vtkIdType>(particles.origin.size()));
}

}  // namespace
}  // namespace sloshsph::viz
