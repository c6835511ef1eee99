#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "sloshsph/cell_list.hpp"

namespace sloshsph {
namespace {

template <int Dim>
std::set<std::pair<Index, Index>> cell_pairs(const std::vector<Vec<Dim>>& points, double radius) {
  CellList<Dim> cells;
  cells.build(points, radius);
  std::set<std::pair<Index, Index>> pairs;
  for (Index a = 0; a < points.size(); ++a) {
    cells.for_each_candidate(points[a], [&](Index b) {
      if (b != a && (points[a] - points[b]).squaredNorm() < radius * radius) pairs.insert({a, b});
    });
  }
  return pairs;
}

template <int Dim>
std::set<std::pair<Index, Index>> brute_pairs(const std::vector<Vec<Dim>>& points, double radius) {
  std::set<std::pair<Index, Index>> pairs;
  for (Index a = 0; a < points.size(); ++a) {
    for (Index b = 0; b < points.size(); ++b) {
      if (b != a && (points[a] - points[b]).squaredNorm() < radius * radius) pairs.insert({a, b});
    }
  }
  return pairs;
}

TEST(CellList, EqualsBruteForceOnRandomPoints2D) {
  std::mt19937 random(42);
  std::uniform_real_distribution<double> coordinate(-1.0, 2.0);
  std::vector<Vec<2>> points(1500);
  for (auto& p : points) p = Vec<2>(coordinate(random), 0.3 * coordinate(random));
  for (const double radius : {0.05, 0.13, 0.5})
    EXPECT_EQ(cell_pairs(points, radius), brute_pairs(points, radius));
}

TEST(CellList, EqualsBruteForceOnRandomPoints3D) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> coordinate(0.0, 1.0);
  std::vector<Vec<3>> points(800);
  for (auto& p : points) p = Vec<3>(coordinate(random), coordinate(random), coordinate(random));
  EXPECT_EQ(cell_pairs(points, 0.12), brute_pairs(points, 0.12));
}

TEST(CellList, PointsExactlyOnCellBordersAndAtTheRadius) {
  // A lattice whose spacing equals the radius, so that points sit on cell borders and pairs
  // sit exactly at the cut-off; plus points at half spacing.
  const double radius = 0.1;
  std::vector<Vec<2>> points;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 12; ++j) {
      points.emplace_back(i * radius, j * radius);
      points.emplace_back((i + 0.5) * radius, j * radius);
    }
  }
  EXPECT_EQ(cell_pairs(points, radius), brute_pairs(points, radius));
  const double wider = radius * 1.0000001;
  EXPECT_EQ(cell_pairs(points, wider), brute_pairs(points, wider));
}

TEST(CellList, QueriesFromOutsideTheGrid) {
  std::vector<Vec<2>> points = {Vec<2>(0, 0), Vec<2>(0.05, 0), Vec<2>(1, 1)};
  CellList<2> cells;
  cells.build(points, 0.1);
  std::vector<Index> found;
  cells.for_each_candidate(Vec<2>(-0.05, 0.0), [&](Index b) { found.push_back(b); });
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, (std::vector<Index>{0, 1}));
  found.clear();
  cells.for_each_candidate(Vec<2>(-5.0, 0.0), [&](Index b) { found.push_back(b); });
  EXPECT_TRUE(found.empty());
}

TEST(CellList, SortedOrderGroupsByCellAndIsStable) {
  std::vector<Vec<2>> points = {Vec<2>(0.95, 0), Vec<2>(0.05, 0), Vec<2>(0.96, 0), Vec<2>(0.06, 0)};
  CellList<2> cells;
  cells.build(points, 0.1);
  EXPECT_EQ(cells.sorted(), (std::vector<Index>{1, 3, 0, 2}));
}

}  // namespace
}  // namespace sloshsph
