#pragma once
// Read-only views of the solver's state for observers (analysis, VTK export, rendering).
// Observers see the run through these and never change it; the solver never knows who looks.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sloshsph {

// Structure-of-arrays view of one particle set. Vector quantities are stored particle-major
// (x0, y0, x1, y1, ... in 2-D), dim values per particle. Pointers stay valid only during the
// observe() call that received them.
struct ParticleView {
  int dim = 2;
  std::size_t count = 0;
  const double* position = nullptr;      // count * dim
  const double* velocity = nullptr;      // count * dim
  const double* density = nullptr;       // count
  const double* pressure = nullptr;      // count
  const double* mass = nullptr;          // count
  const std::int32_t* origin = nullptr;  // compartment index the particle started in, -1 if none
  const std::int64_t* id = nullptr;      // stable particle id
};

struct CompartmentInfo {
  std::string name;                      // "C01" ... "C10"
  std::vector<Eigen::Vector3d> outline;  // closed polygon (z = 0 in 2-D)
  Eigen::Vector3d lower{0, 0, 0};        // bounding box
  Eigen::Vector3d upper{0, 0, 0};
};

// What does not change during a run: the walls to draw and the compartments to colour.
struct SceneInfo {
  int dim = 2;
  std::string case_name;
  std::vector<std::vector<Eigen::Vector3d>> wall_polylines;  // tank outline and ribs
  // 3-D only: the tank's faces (planar polygons) and their inward normals, so that a renderer
  // can draw the far ones and cut away those between the camera and the fluid.
  std::vector<std::vector<Eigen::Vector3d>> wall_faces;
  std::vector<Eigen::Vector3d> wall_face_normals;
  // 3-D only: the mid-chord line from root to tip (z of the section at each x, linear between
  // the points), for a spanwise section view.
  std::vector<Eigen::Vector3d> mid_chord;
  std::vector<CompartmentInfo> compartments;  // empty for scenes without them
  Eigen::Vector3d domain_lower{0, 0, 0};
  Eigen::Vector3d domain_upper{0, 0, 0};
};

struct FrameState {
  double time = 0.0;  // simulated time in the current phase's clock (s)
  std::string phase;  // "settle", "gust", "run"
  std::size_t step = 0;
  ParticleView fluid;
  Eigen::Vector3d centre_of_gravity{0, 0, 0};
  std::vector<double> compartment_mass;  // fluid mass now inside each compartment (per unit depth)
  // A share frame (Observer::observes_own_share on several ranks) holds only rank `piece`'s
  // own particles, of `pieces` ranks, and no centre of gravity or compartment masses.
  int piece = 0;
  int pieces = 1;
};

}  // namespace sloshsph
