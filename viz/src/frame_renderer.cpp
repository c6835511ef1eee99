#include "sloshsph/viz/frame_renderer.hpp"

#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkColorTransferFunction.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace sloshsph::viz {

const std::vector<Rgb>& compartment_palette() {
  static const std::vector<Rgb> palette = {
      Rgb{31, 119, 180},  Rgb{255, 127, 14}, Rgb{44, 160, 44},   Rgb{214, 39, 40},
      Rgb{148, 103, 189}, Rgb{140, 86, 75},  Rgb{227, 119, 194}, Rgb{127, 127, 127},
      Rgb{188, 189, 34},  Rgb{23, 190, 207}};
  return palette;
}

namespace {

constexpr Rgb kNoCompartmentColour{190, 190, 190};

// World box {xmin, ymin, xmax, ymax}.
using Box = std::array<double, 4>;

Box empty_box() {
  const double inf = std::numeric_limits<double>::infinity();
  return {inf, inf, -inf, -inf};
}
bool is_empty(const Box& b) {
  return !(b[2] > b[0]) || !(b[3] > b[1]);
}
void grow(Box& b, double x, double y) {
  b[0] = std::min(b[0], x), b[1] = std::min(b[1], y);
  b[2] = std::max(b[2], x), b[3] = std::max(b[3], y);
}
void grow(Box& b, const Box& other) {
  if (is_empty(other)) return;
  grow(b, other[0], other[1]);
  grow(b, other[2], other[3]);
}

Box walls_box(const SceneInfo& scene) {
  Box box = empty_box();
  for (const auto& line : scene.wall_polylines) {
    for (const auto& p : line) grow(box, p.x(), p.y());
  }
  return box;
}
Box domain_box(const SceneInfo& scene) {
  return {scene.domain_lower.x(), scene.domain_lower.y(), scene.domain_upper.x(),
          scene.domain_upper.y()};
}

// Diverging for pressure (signed around a reference), sequential for speed.
void fill_lookup_table(vtkLookupTable* table, ColorBy color_by) {
  vtkNew<vtkColorTransferFunction> ramp;
  if (color_by == ColorBy::pressure) {
    ramp->SetColorSpaceToDiverging();
    ramp->AddRGBPoint(0.0, 0.230, 0.299, 0.754);
    ramp->AddRGBPoint(1.0, 0.706, 0.016, 0.150);
  } else {  // viridis control points
    ramp->AddRGBPoint(0.00, 0.267, 0.005, 0.329);
    ramp->AddRGBPoint(0.25, 0.231, 0.322, 0.545);
    ramp->AddRGBPoint(0.50, 0.129, 0.569, 0.549);
    ramp->AddRGBPoint(0.75, 0.369, 0.788, 0.384);
    ramp->AddRGBPoint(1.00, 0.992, 0.906, 0.145);
  }
  constexpr int kColours = 256;
  table->SetNumberOfTableValues(kColours);
  for (int i = 0; i < kColours; ++i) {
    double rgb[3];
    ramp->GetColor(static_cast<double>(i) / (kColours - 1), rgb);
    table->SetTableValue(i, rgb[0], rgb[1], rgb[2], 1.0);
  }
  table->Build();
}

}  // namespace

struct FrameRenderer::Impl {
  OffscreenContext& context;
  FrameStyle style;
  SceneInfo scene;

  vtkNew<vtkRenderer> scene_renderer;
  vtkNew<vtkRenderer> side_renderer;  // legend or scalar bar, in a strip right of the scene
  // 3-D with FrameStyle::section: the mid-chord section below the oblique view.
  vtkNew<vtkRenderer> section_renderer;
  vtkNew<vtkPoints> section_points;
  vtkNew<vtkUnsignedCharArray> section_colours;
  vtkNew<vtkFloatArray> section_scalar;
  vtkNew<vtkPolyData> section_fluid;
  vtkNew<vtkPolyDataMapper> section_mapper;
  vtkNew<vtkActor> section_actor;
  vtkNew<vtkPolyData> section_walls;
  vtkNew<vtkPolyDataMapper> section_walls_mapper;
  vtkNew<vtkActor> section_walls_actor;
  double section_pixels_per_metre = 1.0;

  vtkNew<vtkPoints> fluid_points;
  vtkNew<vtkCellArray> fluid_vertices;
  vtkNew<vtkUnsignedCharArray> fluid_colours;
  vtkNew<vtkFloatArray> fluid_scalar;
  vtkNew<vtkPolyData> fluid;
  vtkNew<vtkPolyDataMapper> fluid_mapper;
  vtkNew<vtkActor> fluid_actor;
  vtkNew<vtkLookupTable> lookup_table;
  double scalar_low = std::numeric_limits<double>::infinity();
  double scalar_high = -std::numeric_limits<double>::infinity();

  vtkNew<vtkPolyData> walls;
  vtkNew<vtkPolyDataMapper> walls_mapper;
  vtkNew<vtkActor> walls_actor;
  // 3-D: the faces behind the fluid, seen from the camera, drawn translucent; those in front
  // are cut away (only their edges, in `walls`, are drawn).
  vtkNew<vtkPolyData> far_faces;
  vtkNew<vtkPolyDataMapper> far_faces_mapper;
  vtkNew<vtkActor> far_faces_actor;

  vtkNew<vtkPoints> gravity_point;
  vtkNew<vtkPolyData> gravity;
  vtkNew<vtkPolyDataMapper> gravity_mapper;
  vtkNew<vtkActor> gravity_ring;  // black disc behind the red one: visible on any fluid colour
  vtkNew<vtkActor> gravity_dot;

  vtkNew<vtkTextActor> time_text;
  vtkNew<vtkPolyData> legend_squares;  // display coordinates of the side strip
  vtkNew<vtkPolyDataMapper2D> legend_mapper;
  vtkNew<vtkActor2D> legend_actor;
  std::vector<vtkSmartPointer<vtkTextActor>> legend_labels;
  vtkNew<vtkScalarBarActor> scalar_bar;
  vtkNew<vtkTextActor> scalar_bar_title;

  std::vector<bool> ever_filled;
  Box framed = empty_box();
  double pixels_per_metre = 1.0;

  bool three_d() const { return scene.dim == 3; }
  bool section_view() const { return three_d() && style.section; }
  // Share of the frame's height the oblique (or 2-D) view takes; the section has the rest.
  double scene_fraction() const { return section_view() ? 0.6 : 1.0; }
  // 3-D: the unit vector from the focal point to the camera (oblique: from aft of the rear
  // spar, above, a little from the root, so that the span runs left to right as in 2-D), and
  // the screen axes it gives with y up.
  Eigen::Vector3d eye_direction = Eigen::Vector3d(-0.25, 0.8, 1.0).normalized();
  Eigen::Vector3d screen_right() const {
    return Eigen::Vector3d::UnitY().cross(eye_direction).normalized();
  }
  Eigen::Vector3d screen_up() const { return eye_direction.cross(screen_right()).normalized(); }
  double scene_depth = 1.0;  // the tank's diagonal: how far the camera and markers stand off

  Impl(OffscreenContext& c, FrameStyle s) : context(c), style(std::move(s)) {}

  int side_strip_pixels() const { return std::max(64, style.height / 4); }
  int font_pixels() const { return std::max(10, style.height / 20); }

  void build_pipeline();
  void build_walls();
  void build_legend();
  void update_fluid(const ParticleView& view);
  void update_region(const FrameState& state);
  void frame_camera();
  void frame_camera_3d();
  void build_section();
  void update_section(const ParticleView& view, double spacing);
  void frame_section_camera();
};

void FrameRenderer::Impl::build_pipeline() {
  const double strip = static_cast<double>(side_strip_pixels()) / style.width;
  scene_renderer->SetViewport(0.0, 0.0, 1.0 - strip, 1.0);
  side_renderer->SetViewport(1.0 - strip, 0.0, 1.0, 1.0);
  for (vtkRenderer* r : {scene_renderer.Get(), side_renderer.Get()}) {
    r->SetBackground(1.0, 1.0, 1.0);
  }
  scene_renderer->GetActiveCamera()->ParallelProjectionOn();

  fluid->SetPoints(fluid_points);
  fluid->SetVerts(fluid_vertices);
  fluid_colours->SetName("compartment_colour");
  fluid_colours->SetNumberOfComponents(3);
  fluid_scalar->SetName("scalar");
  fluid_mapper->SetInputData(fluid);
  fluid_mapper->SetScalarModeToUsePointData();
  if (style.color_by == ColorBy::compartment) {
    fluid->GetPointData()->SetScalars(fluid_colours);
    fluid_mapper->SetColorModeToDirectScalars();
  } else {
    fluid->GetPointData()->SetScalars(fluid_scalar);
    fill_lookup_table(lookup_table, style.color_by);
    fluid_mapper->SetLookupTable(lookup_table);
    fluid_mapper->SetColorModeToMapScalars();
    fluid_mapper->UseLookupTableScalarRangeOn();
  }
  fluid_mapper->ScalarVisibilityOn();
  fluid_actor->SetMapper(fluid_mapper);
  fluid_actor->GetProperty()->LightingOff();
  scene_renderer->AddActor(fluid_actor);

  walls_mapper->SetInputData(walls);
  walls_actor->SetMapper(walls_mapper);
  walls_actor->GetProperty()->SetColor(0.0, 0.0, 0.0);
  walls_actor->GetProperty()->LightingOff();
  walls_actor->GetProperty()->SetLineWidth(
      std::max(1.0f, static_cast<float>(style.height) / 240.f));
  scene_renderer->AddActor(walls_actor);

  far_faces_mapper->SetInputData(far_faces);
  far_faces_mapper->ScalarVisibilityOff();
  far_faces_actor->SetMapper(far_faces_mapper);
  far_faces_actor->GetProperty()->SetColor(0.55, 0.6, 0.65);
  far_faces_actor->GetProperty()->SetOpacity(0.18);
  far_faces_actor->GetProperty()->LightingOff();
  far_faces_actor->SetVisibility(false);
  scene_renderer->AddActor(far_faces_actor);

  gravity_point->SetNumberOfPoints(1);
  gravity_point->SetPoint(0, 0.0, 0.0, 0.0);
  gravity->SetPoints(gravity_point);
  vtkNew<vtkCellArray> gravity_vertex;
  const vtkIdType only_point = 0;
  gravity_vertex->InsertNextCell(1, &only_point);
  gravity->SetVerts(gravity_vertex);
  gravity_mapper->SetInputData(gravity);
  gravity_mapper->ScalarVisibilityOff();
  const float dot_pixels = std::max(6.0f, static_cast<float>(style.height) / 32.f);
  for (vtkActor* a : {gravity_ring.Get(), gravity_dot.Get()}) {
    a->SetMapper(gravity_mapper);
    a->GetProperty()->LightingOff();
    a->GetProperty()->RenderPointsAsSpheresOn();
    scene_renderer->AddActor(a);
  }
  gravity_ring->GetProperty()->SetColor(0.0, 0.0, 0.0);
  gravity_ring->GetProperty()->SetPointSize(dot_pixels + std::max(3.0f, dot_pixels / 3.f));
  gravity_dot->GetProperty()->SetColor(1.0, 0.0, 0.0);
  gravity_dot->GetProperty()->SetPointSize(dot_pixels);

  vtkTextProperty* text = time_text->GetTextProperty();
  text->SetFontSize(font_pixels());
  text->SetColor(0.0, 0.0, 0.0);
  text->SetFontFamilyToArial();
  text->SetJustificationToLeft();
  text->SetVerticalJustificationToTop();
  time_text->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  time_text->SetPosition(0.01, 0.97);
  scene_renderer->AddActor2D(time_text);

  if (style.color_by == ColorBy::compartment) {
  } else {
    // The bar's own title collides with its top label in a narrow strip: use a text actor.
    vtkTextProperty* title = scalar_bar_title->GetTextProperty();
    title->ShallowCopy(text);
    scalar_bar_title->SetInput(style.color_by == ColorBy::pressure ? "p [Pa]" : "|v| [m/s]");
    scalar_bar_title->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    scalar_bar_title->SetPosition(0.08, 0.97);
    side_renderer->AddActor2D(scalar_bar_title);

    scalar_bar->SetLookupTable(lookup_table);
    scalar_bar->SetNumberOfLabels(5);
    scalar_bar->SetLabelFormat(style.color_by == ColorBy::pressure ? "%.0f" : "%.2f");
    scalar_bar->UnconstrainedFontSizeOn();
    vtkTextProperty* labels = scalar_bar->GetLabelTextProperty();
    labels->SetFontSize(font_pixels() * 3 / 4);
    labels->SetColor(0.0, 0.0, 0.0);
    labels->SetFontFamilyToArial();
    labels->ShadowOff();
    labels->ItalicOff();
    labels->BoldOff();
    scalar_bar->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    // Leave half a label height free at both ends of the bar, and the title above it.
    const double label = 0.75 * font_pixels() / style.height;
    const double bottom = 0.02 + label;
    const double top = 0.97 - 1.4 * font_pixels() / style.height - label;
    scalar_bar->SetPosition(0.08, bottom);
    scalar_bar->SetPosition2(0.9, top - bottom);
    scalar_bar->SetBarRatio(0.25);
    side_renderer->AddActor2D(scalar_bar);
  }
}

void FrameRenderer::Impl::build_walls() {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> lines;
  for (const auto& polyline : scene.wall_polylines) {
    if (polyline.size() < 2) continue;
    lines->InsertNextCell(static_cast<vtkIdType>(polyline.size()));
    for (const auto& p : polyline)
      lines->InsertCellPoint(points->InsertNextPoint(p.x(), p.y(), three_d() ? p.z() : 0.0));
  }
  walls->SetPoints(points);
  walls->SetLines(lines);

  vtkNew<vtkPoints> face_points;
  vtkNew<vtkCellArray> polygons;
  for (std::size_t f = 0; f < scene.wall_faces.size(); ++f) {
    // A face whose inward normal points at the camera lies behind the fluid.
    if (f >= scene.wall_face_normals.size() || scene.wall_face_normals[f].dot(eye_direction) <= 0.0)
      continue;
    const auto& face = scene.wall_faces[f];
    polygons->InsertNextCell(static_cast<vtkIdType>(face.size()));
    for (const auto& p : face)
      polygons->InsertCellPoint(face_points->InsertNextPoint(p.x(), p.y(), p.z()));
  }
  far_faces->SetPoints(face_points);
  far_faces->SetPolys(polygons);
  // 2-D draws the walls and markers in front of the fluid plane; 3-D keeps them where they are
  // (the marker is moved toward the camera each frame instead).
  const double front = three_d() ? 0.0 : 1.0;
  walls_actor->SetPosition(0.0, 0.0, front);
  gravity_ring->SetPosition(0.0, 0.0, 2.0 * front);
  gravity_dot->SetPosition(0.0, 0.0, 3.0 * front);
  far_faces_actor->SetVisibility(three_d() && polygons->GetNumberOfCells() > 0);
  if (three_d()) {
    const Eigen::Vector3d diagonal = scene.domain_upper - scene.domain_lower;
    scene_depth = std::max(1e-6, diagonal.norm());
    const Eigen::Vector3d nearer = 0.01 * scene_depth * eye_direction;  // the dot over its ring
    gravity_dot->SetPosition(nearer.x(), nearer.y(), nearer.z());
  }
}

void FrameRenderer::Impl::build_legend() {
  // Drawn by hand (squares + text actors): vtkLegendBoxActor colours each name like its symbol,
  // which makes the light palette entries hard to read on white.
  for (auto& label : legend_labels) side_renderer->RemoveActor2D(label);
  legend_labels.clear();
  if (style.color_by != ColorBy::compartment) return;
  const int entries = static_cast<int>(scene.compartments.size());
  // Rows as tall as the text needs, but never more than the strip holds.
  const double row_px = std::min(1.5 * font_pixels(), 0.94 * style.height / std::max(entries, 1));
  const double square_px = 0.7 * row_px;
  const double left_px = 0.1 * side_strip_pixels();
  vtkNew<vtkPoints> corners;
  vtkNew<vtkCellArray> squares;
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetNumberOfComponents(3);
  for (int i = 0; i < entries; ++i) {
    const double top = style.height * 0.97 - i * row_px;
    const double bottom = top - square_px;
    const vtkIdType first = corners->GetNumberOfPoints();
    corners->InsertNextPoint(left_px, bottom, 0);
    corners->InsertNextPoint(left_px + square_px, bottom, 0);
    corners->InsertNextPoint(left_px + square_px, top, 0);
    corners->InsertNextPoint(left_px, top, 0);
    const vtkIdType ids[4] = {first, first + 1, first + 2, first + 3};
    squares->InsertNextCell(4, ids);
    colours->InsertNextTypedTuple(
        style.palette[static_cast<std::size_t>(i) % style.palette.size()].data());

    vtkNew<vtkTextActor> label;
    label->SetInput(scene.compartments[static_cast<std::size_t>(i)].name.c_str());
    vtkTextProperty* text = label->GetTextProperty();
    text->SetFontSize(static_cast<int>(std::max(8.0, 0.8 * row_px)));
    text->SetFontFamilyToArial();
    text->SetColor(0.0, 0.0, 0.0);
    text->SetVerticalJustificationToCentered();
    label->GetPositionCoordinate()->SetCoordinateSystemToViewport();
    label->SetPosition(left_px + 1.5 * square_px, 0.5 * (top + bottom));
    side_renderer->AddActor2D(label);
    legend_labels.emplace_back(label);
  }
  legend_squares->SetPoints(corners);
  legend_squares->SetPolys(squares);
  legend_squares->GetCellData()->SetScalars(colours);
  legend_mapper->SetInputData(legend_squares);
  legend_mapper->SetScalarModeToUseCellData();
  legend_actor->SetMapper(legend_mapper);
  side_renderer->AddActor2D(legend_actor);
}

void FrameRenderer::Impl::update_fluid(const ParticleView& view) {
  const auto count = static_cast<vtkIdType>(view.count);
  if (fluid_points->GetNumberOfPoints() != count) {
    // Only when the particle count changes (never, in practice): resize and rebuild vertices.
    fluid_points->SetDataTypeToFloat();
    fluid_points->SetNumberOfPoints(count);
    vtkNew<vtkIdTypeArray> offsets;
    vtkNew<vtkIdTypeArray> connectivity;
    offsets->SetNumberOfValues(count + 1);
    connectivity->SetNumberOfValues(count);
    for (vtkIdType i = 0; i < count; ++i) offsets->SetValue(i, i), connectivity->SetValue(i, i);
    offsets->SetValue(count, count);
    fluid_vertices->SetData(offsets, connectivity);
    fluid_colours->SetNumberOfTuples(count);
    fluid_scalar->SetNumberOfTuples(count);
  }
  auto* xyz = static_cast<float*>(fluid_points->GetData()->GetVoidPointer(0));
  const int dim = view.dim;
  for (vtkIdType i = 0; i < count; ++i) {
    const double* p = view.position + i * dim;
    xyz[3 * i] = static_cast<float>(p[0]);
    xyz[3 * i + 1] = static_cast<float>(dim > 1 ? p[1] : 0.0);
    xyz[3 * i + 2] = static_cast<float>(dim > 2 ? p[2] : 0.0);
  }
  fluid_points->Modified();

  if (style.color_by == ColorBy::compartment) {
    std::uint8_t* rgb = fluid_colours->GetPointer(0);
    const auto palette_size = static_cast<std::int32_t>(style.palette.size());
    for (vtkIdType i = 0; i < count; ++i) {
      const std::int32_t origin = view.origin ? view.origin[i] : -1;
      const Rgb& c = origin >= 0 ? style.palette[static_cast<std::size_t>(origin % palette_size)]
                                 : kNoCompartmentColour;
      std::copy(c.begin(), c.end(), rgb + 3 * i);
    }
    fluid_colours->Modified();
    return;
  }
  float* value = fluid_scalar->GetPointer(0);
  for (vtkIdType i = 0; i < count; ++i) {
    double v = 0.0;
    if (style.color_by == ColorBy::pressure) {
      v = view.pressure ? view.pressure[i] : 0.0;
    } else if (view.velocity) {
      for (int d = 0; d < dim; ++d) v += view.velocity[i * dim + d] * view.velocity[i * dim + d];
      v = std::sqrt(v);
    }
    value[i] = static_cast<float>(v);
    scalar_low = std::min(scalar_low, v);
    scalar_high = std::max(scalar_high, v);
  }
  fluid_scalar->Modified();
  double low = scalar_low, high = scalar_high;
  if (style.color_range) low = (*style.color_range)[0], high = (*style.color_range)[1];
  if (!(high > low)) high = low + 1.0;
  lookup_table->SetTableRange(low, high);
}

void FrameRenderer::Impl::update_region(const FrameState& state) {
  if (three_d()) return;  // 3-D frames the whole tank (frame_camera_3d)
  Box wanted = empty_box();
  switch (style.region_mode) {
    case FrameStyle::Region::fixed:
      wanted = style.region;
      break;
    case FrameStyle::Region::tank:
      wanted = walls_box(scene);
      if (is_empty(wanted)) wanted = domain_box(scene);
      break;
    case FrameStyle::Region::automatic:
      if (scene.compartments.empty()) {
        wanted = domain_box(scene);
        break;
      }
      ever_filled.resize(scene.compartments.size(), false);
      for (std::size_t c = 0; c < scene.compartments.size(); ++c) {
        if (c < state.compartment_mass.size() && state.compartment_mass[c] > 0.0) {
          ever_filled[c] = true;
        }
        if (ever_filled[c]) {
          const auto& info = scene.compartments[c];
          grow(wanted, Box{info.lower.x(), info.lower.y(), info.upper.x(), info.upper.y()});
        }
      }
      if (is_empty(wanted)) wanted = walls_box(scene);
      if (is_empty(wanted)) wanted = domain_box(scene);
      break;
  }
  if (is_empty(wanted)) {  // nothing to go by: the particles themselves
    double bounds[6];
    fluid_points->GetBounds(bounds);
    wanted = {bounds[0], bounds[2], bounds[1], bounds[3]};
  }
  if (style.region_mode == FrameStyle::Region::automatic) {
    grow(framed, wanted);  // the view only grows, so a movie does not jump
  } else {
    framed = wanted;
  }
}

void FrameRenderer::Impl::frame_camera() {
  // Fill the width with a small margin; centre vertically in the band below the time text.
  const double scene_width_px = style.width - side_strip_pixels();
  const double margin_x = 0.015 * scene_width_px;
  const double top_band = 2.0 * font_pixels();
  const double margin_bottom = 0.04 * style.height;
  const double usable_w = std::max(1.0, scene_width_px - 2 * margin_x);
  const double usable_h = std::max(1.0, style.height - top_band - margin_bottom);
  double w = framed[2] - framed[0], h = framed[3] - framed[1];
  if (!(w > 0)) w = 1.0;
  if (!(h > 0)) h = 1.0;
  pixels_per_metre = std::min(usable_w / w, usable_h / h);
  const double centre_x = 0.5 * (framed[0] + framed[2]);
  const double band_centre_px = margin_bottom + 0.5 * usable_h;
  const double centre_y =
      0.5 * (framed[1] + framed[3]) + (0.5 * style.height - band_centre_px) / pixels_per_metre;
  vtkCamera* camera = scene_renderer->GetActiveCamera();
  camera->SetFocalPoint(centre_x, centre_y, 0.0);
  camera->SetPosition(centre_x, centre_y, 10.0);
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetParallelScale(0.5 * style.height / pixels_per_metre);
  camera->SetClippingRange(1.0, 20.0);
}

void FrameRenderer::Impl::frame_camera_3d() {
  // The projection of the tank's box onto the screen axes: parallel projection, so that the
  // skins keep their proportions along the span; fill the width or the band below the text.
  const Eigen::Vector3d right = screen_right(), up = screen_up();
  const Eigen::Vector3d& low = scene.domain_lower;
  const Eigen::Vector3d& high = scene.domain_upper;
  double r_min = std::numeric_limits<double>::infinity(), r_max = -r_min;
  double u_min = r_min, u_max = -r_min;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p((corner & 1) ? high.x() : low.x(), (corner & 2) ? high.y() : low.y(),
                            (corner & 4) ? high.z() : low.z());
    r_min = std::min(r_min, right.dot(p)), r_max = std::max(r_max, right.dot(p));
    u_min = std::min(u_min, up.dot(p)), u_max = std::max(u_max, up.dot(p));
  }
  const double scene_width_px = style.width - side_strip_pixels();
  const double view_height = scene_fraction() * style.height;
  const double margin_x = 0.015 * scene_width_px;
  const double top_band = 2.0 * font_pixels();
  const double margin_bottom = 0.04 * view_height;
  const double usable_w = std::max(1.0, scene_width_px - 2 * margin_x);
  const double usable_h = std::max(1.0, view_height - top_band - margin_bottom);
  const double w = r_max > r_min ? r_max - r_min : 1.0, h = u_max > u_min ? u_max - u_min : 1.0;
  pixels_per_metre = std::min(usable_w / w, usable_h / h);
  const double band_centre_px = margin_bottom + 0.5 * usable_h;
  const double centre_r = 0.5 * (r_min + r_max);
  const double centre_u =
      0.5 * (u_min + u_max) + (0.5 * view_height - band_centre_px) / pixels_per_metre;
  const Eigen::Vector3d middle = 0.5 * (low + high);
  const Eigen::Vector3d focal =
      middle + (centre_r - right.dot(middle)) * right + (centre_u - up.dot(middle)) * up;
  const Eigen::Vector3d eye = focal + 2.0 * scene_depth * eye_direction;
  vtkCamera* camera = scene_renderer->GetActiveCamera();
  camera->SetFocalPoint(focal.x(), focal.y(), focal.z());
  camera->SetPosition(eye.x(), eye.y(), eye.z());
  camera->SetViewUp(up.x(), up.y(), up.z());
  camera->SetParallelScale(0.5 * view_height / pixels_per_metre);
  camera->SetClippingRange(0.5 * scene_depth, 3.5 * scene_depth);
  framed = {r_min, u_min, r_max, u_max};
}

void FrameRenderer::Impl::build_section() {
  const double strip = static_cast<double>(side_strip_pixels()) / style.width;
  const double split = 1.0 - scene_fraction();
  scene_renderer->SetViewport(0.0, split, 1.0 - strip, 1.0);
  section_renderer->SetViewport(0.0, 0.0, 1.0 - strip, split);
  if (!section_view()) return;
  section_renderer->SetBackground(0.96, 0.96, 0.96);  // set apart from the view above
  section_renderer->GetActiveCamera()->ParallelProjectionOn();
  section_fluid->SetPoints(section_points);
  section_colours->SetNumberOfComponents(3);
  section_mapper->SetInputData(section_fluid);
  section_mapper->SetScalarModeToUsePointData();
  if (style.color_by == ColorBy::compartment) {
    section_fluid->GetPointData()->SetScalars(section_colours);
    section_mapper->SetColorModeToDirectScalars();
  } else {
    section_fluid->GetPointData()->SetScalars(section_scalar);
    section_mapper->SetLookupTable(lookup_table);
    section_mapper->SetColorModeToMapScalars();
    section_mapper->UseLookupTableScalarRangeOn();
  }
  section_actor->SetMapper(section_mapper);
  section_actor->GetProperty()->LightingOff();
  section_renderer->AddActor(section_actor);
  // The compartments' sides (x-y outlines): the section's skins, ends and rib stations.
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> lines;
  for (const auto& c : scene.compartments) {
    if (c.outline.size() < 2) continue;
    lines->InsertNextCell(static_cast<vtkIdType>(c.outline.size() + 1));
    for (const auto& p : c.outline)
      lines->InsertCellPoint(points->InsertNextPoint(p.x(), p.y(), 1.0));
    lines->InsertCellPoint(
        points->InsertNextPoint(c.outline.front().x(), c.outline.front().y(), 1.0));
  }
  section_walls->SetPoints(points);
  section_walls->SetLines(lines);
  section_walls_mapper->SetInputData(section_walls);
  section_walls_actor->SetMapper(section_walls_mapper);
  section_walls_actor->GetProperty()->SetColor(0.0, 0.0, 0.0);
  section_walls_actor->GetProperty()->LightingOff();
  section_walls_actor->GetProperty()->SetLineWidth(
      std::max(1.0f, static_cast<float>(style.height) / 240.f));
  section_renderer->AddActor(section_walls_actor);
}

void FrameRenderer::Impl::update_section(const ParticleView& view, double spacing) {
  // The fluid within one particle spacing of the mid-chord plane, flattened onto z = 0.
  auto mid_chord_z = [&](double x) {
    const auto& line = scene.mid_chord;
    if (line.empty()) return 0.5 * (scene.domain_lower.z() + scene.domain_upper.z());
    if (line.size() == 1 || x <= line.front().x()) return line.front().z();
    for (std::size_t k = 1; k < line.size(); ++k) {
      if (x <= line[k].x()) {
        const double f = (x - line[k - 1].x()) / (line[k].x() - line[k - 1].x());
        return line[k - 1].z() + f * (line[k].z() - line[k - 1].z());
      }
    }
    return line.back().z();
  };
  const double half = 0.5 * (spacing > 0.0 ? spacing : 0.01);
  vtkNew<vtkCellArray> vertices;
  section_points->Reset();
  section_colours->Reset();
  section_scalar->Reset();
  const std::uint8_t* rgb = fluid_colours->GetPointer(0);
  const float* value = fluid_scalar->GetPointer(0);
  for (std::size_t i = 0; i < view.count; ++i) {
    const double* p = view.position + 3 * i;
    if (std::abs(p[2] - mid_chord_z(p[0])) > half) continue;
    const vtkIdType id = section_points->InsertNextPoint(p[0], p[1], 0.0);
    vertices->InsertNextCell(1, &id);
    if (style.color_by == ColorBy::compartment) {
      section_colours->InsertNextTypedTuple(rgb + 3 * i);
    } else {
      section_scalar->InsertNextValue(value[i]);
    }
  }
  section_fluid->SetVerts(vertices);
  section_points->Modified();
  section_colours->Modified();
  section_scalar->Modified();
  section_fluid->Modified();
}

void FrameRenderer::Impl::frame_section_camera() {
  // The tank's x-y extent, seen along the chord, filling the lower band.
  const double scene_width_px = style.width - side_strip_pixels();
  const double view_height = (1.0 - scene_fraction()) * style.height;
  const double usable_w = std::max(1.0, 0.97 * scene_width_px);
  const double usable_h = std::max(1.0, 0.9 * view_height);
  const Eigen::Vector3d& low = scene.domain_lower;
  const Eigen::Vector3d& high = scene.domain_upper;
  const double w = high.x() > low.x() ? high.x() - low.x() : 1.0;
  const double h = high.y() > low.y() ? high.y() - low.y() : 1.0;
  section_pixels_per_metre = std::min(usable_w / w, usable_h / h);
  const double cx = 0.5 * (low.x() + high.x()), cy = 0.5 * (low.y() + high.y());
  vtkCamera* camera = section_renderer->GetActiveCamera();
  camera->SetFocalPoint(cx, cy, 0.0);
  camera->SetPosition(cx, cy, 10.0);
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetParallelScale(0.5 * view_height / section_pixels_per_metre);
  camera->SetClippingRange(1.0, 20.0);
}

FrameRenderer::FrameRenderer(OffscreenContext& context, FrameStyle style)
    : impl_(std::make_unique<Impl>(context, std::move(style))) {
  if (impl_->style.palette.empty()) impl_->style.palette = compartment_palette();
  impl_->build_pipeline();
}

FrameRenderer::~FrameRenderer() = default;

void FrameRenderer::set_scene(const SceneInfo& scene) {
  impl_->scene = scene;
  impl_->ever_filled.assign(scene.compartments.size(), false);
  impl_->framed = empty_box();
  impl_->build_walls();
  impl_->build_legend();
  impl_->build_section();
}

void FrameRenderer::render(const FrameState& state) {
  Impl& m = *impl_;
  m.update_fluid(state.fluid);
  m.update_region(state);
  if (m.three_d()) {
    m.frame_camera_3d();
  } else {
    m.frame_camera();
  }

  double point_pixels = m.style.point_size;
  if (point_pixels <= 0.0) {
    // Particle spacing from the area each one carries (mass / density per unit depth in 2-D).
    double spacing = 0.0;
    const ParticleView& view = state.fluid;
    if (view.count > 0 && view.mass && view.density && view.density[0] > 0.0) {
      spacing = view.dim == 3 ? std::cbrt(view.mass[0] / view.density[0])
                              : std::sqrt(view.mass[0] / view.density[0]);
    }
    point_pixels = spacing > 0.0 ? 1.1 * spacing * m.pixels_per_metre : 2.0;
  }
  point_pixels = std::clamp(point_pixels, 1.0, 64.0);
  m.fluid_actor->GetProperty()->SetPointSize(static_cast<float>(point_pixels));
  m.fluid_actor->GetProperty()->SetRenderPointsAsSpheres(point_pixels >= 3.0);
  if (m.section_view()) {
    const ParticleView& view = state.fluid;
    const double spacing = view.count > 0 && view.mass && view.density && view.density[0] > 0.0
                               ? std::cbrt(view.mass[0] / view.density[0])
                               : 0.0;
    m.update_section(view, spacing);
    m.frame_section_camera();
    const double pixels =
        m.style.point_size > 0.0 ? m.style.point_size : 1.1 * spacing * m.section_pixels_per_metre;
    m.section_actor->GetProperty()->SetPointSize(static_cast<float>(std::clamp(pixels, 1.0, 64.0)));
  }

  const auto& g = state.centre_of_gravity;
  if (m.three_d()) {
    // Toward the camera along the line of sight: drawn over the fuel at its own place.
    const Eigen::Vector3d marker = g + m.scene_depth * m.eye_direction;
    m.gravity_point->SetPoint(0, marker.data());
  } else {
    m.gravity_point->SetPoint(0, g.x(), g.y(), 0.0);
  }
  m.gravity_point->Modified();

  char label[96];
  std::snprintf(label, sizeof label, "t = %.3f s  %s", state.time, state.phase.c_str());
  m.time_text->SetInput(label);

  m.context.set_size(m.style.width, m.style.height);
  if (m.section_view()) {
    m.context.show({m.scene_renderer, m.section_renderer, m.side_renderer});
  } else {
    m.context.show({m.scene_renderer, m.side_renderer});
  }
  m.context.render();
}

std::array<double, 4> FrameRenderer::framed_region() const {
  return impl_->framed;
}

}  // namespace sloshsph::viz
