// VTU/PVD output reads back with VTK's reader, with the right points, arrays and times.
#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include "pvd_entries.hpp"
#include "sloshsph/viz/observers.hpp"
#include "test_support.hpp"

namespace sloshsph::viz {
namespace {

using testing::PvdEntry;
using testing::read_text;

std::vector<PvdEntry> parse_pvd(const std::filesystem::path& file) {
  const std::string text = read_text(file);
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(text.find("</VTKFile>"), std::string::npos);
  return testing::pvd_entries(text);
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

// One of two ranks, in one process: the ranks take turns, so each reduction is the rank's own
// value (rank 1 writes its pieces before rank 0 writes the summaries that name them).
class TurnTakingRank final : public Communicator {
 public:
  explicit TurnTakingRank(int rank) : rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return 2; }
  double max(double value) const override { return value; }
  double min(double value) const override { return value; }
  bool any(bool value) const override {
    ++barriers;
    return value;
  }
  void sum(std::vector<std::int64_t>&) const override {}
  std::vector<ByteBuffer> exchange(std::vector<ByteBuffer> outgoing) const override {
    return outgoing;
  }
  mutable int barriers = 0;

 private:
  int rank_;
};

// The particles from `first` on (count of them), as a rank holding that share would see them.
ParticleView share_of(const ParticleView& all, std::size_t first, std::size_t count) {
  ParticleView v = all;
  const auto dim = static_cast<std::size_t>(all.dim);
  v.count = count;
  v.position += first * dim;
  v.velocity += first * dim;
  v.density += first;
  v.pressure += first;
  v.mass += first;
  v.origin += first;
  v.id += first;
  return v;
}

TEST(VtuExport, RanksWritePiecesThatParaViewReadsAsOneDataSet) {
  const auto dir = testing::scratch_dir("vtu_pieces");
  const SceneInfo scene = testing::make_test_scene();
  auto particles = testing::load_stored_particles();
  const std::size_t n = particles.id.size(), split = n / 3;
  const TurnTakingRank rank0(0), rank1(1);
  VtuObserver first(dir, Compressor::zlib, 0.1, nullptr, &rank0);
  VtuObserver second(dir, Compressor::zlib, 0.1, nullptr, &rank1);
  EXPECT_TRUE(first.observes_own_share() && second.observes_own_share());
  EXPECT_FALSE(VtuObserver(dir, Compressor::zlib, 0.1, nullptr).observes_own_share());
  second.begin(scene);
  EXPECT_FALSE(std::filesystem::exists(dir / "walls.vtu"));  // rank 0 writes the shared files
  first.begin(scene);
  EXPECT_TRUE(std::filesystem::exists(dir / "walls.vtu"));

  for (const double time : {0.0, 0.1}) {
    particles.pressure[n - 1] = 2000.0 + time;  // in rank 1's share
    FrameState frame = testing::make_frame(particles, scene, time, "settle");
    const ParticleView all = frame.fluid;
    frame.pieces = 2;
    frame.piece = 1;
    frame.fluid = share_of(all, split, n - split);
    second.observe(frame);
    if (time == 0.0) {
      EXPECT_FALSE(std::filesystem::exists(dir / "particles.pvd"));
    }
    frame.piece = 0;
    frame.fluid = share_of(all, 0, split);
    first.observe(frame);
  }
  EXPECT_EQ(rank0.barriers, 2);  // one per frame, before the summary
  EXPECT_EQ(rank1.barriers, 2);

  const auto entries = parse_pvd(dir / "particles.pvd");
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[1].file, "particles_00001.pvtu");
  EXPECT_DOUBLE_EQ(entries[1].time, 0.1);
  for (const char* piece : {"particles_00001_0.vtu", "particles_00001_1.vtu"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / piece)) << piece;
  }
  vtkNew<vtkXMLPUnstructuredGridReader> reader;
  reader->SetFileName((dir / entries[1].file).string().c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  ASSERT_EQ(grid->GetNumberOfPoints(), static_cast<vtkIdType>(n));  // both pieces, whole
  EXPECT_EQ(grid->GetNumberOfCells(), grid->GetNumberOfPoints());
  vtkPointData* data = grid->GetPointData();
  for (const char* name : {"velocity", "pressure", "density", "compartment", "id"}) {
    ASSERT_NE(data->GetArray(name), nullptr) << name;
  }
  EXPECT_EQ(data->GetArray("velocity")->GetNumberOfComponents(), 3);
  EXPECT_EQ(std::string(data->GetScalars()->GetName()), "pressure");
  for (std::size_t i = 0; i < n; ++i) {  // the pieces in rank order
    ASSERT_EQ(data->GetArray("id")->GetTuple1(static_cast<vtkIdType>(i)),
              static_cast<double>(particles.id[i]));
  }
  EXPECT_NEAR(data->GetArray("pressure")->GetTuple1(static_cast<vtkIdType>(n - 1)), 2000.1, 1e-3);
  double point[3];
  grid->GetPoint(static_cast<vtkIdType>(split), point);
  EXPECT_NEAR(point[0], particles.position[2 * split], 1e-5);
  ASSERT_NE(grid->GetFieldData()->GetArray("TimeValue"), nullptr);
  EXPECT_DOUBLE_EQ(grid->GetFieldData()->GetArray("TimeValue")->GetTuple1(0), 0.1);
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
