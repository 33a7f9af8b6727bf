// Marks on a board (worlds::MarkSpec) in a SimWorld: Wiping Board's eraser
// resting on its line with its own weight wipes nothing and reads that
// weight as its press; pressed harder than min_force_n it wipes the cells
// under its face and no others; the seed lays the line on the board; and
// wiping is a pure function of the seed.
#include <gtest/gtest.h>

#include <cstdio>

#include "idle_hashes.h"
#include "sail/common/check.h"
#include "sail/server/sim_world.h"

namespace sail::server {
namespace {

const std::string kData = SAIL_TEST_DATA_DIR;

// Wiping Board with its line fixed along x and the eraser, flat and
// unturned, standing on the line's middle; `eraser_mass_kg` sets its press.
worlds::WorldSpec EraserOnTheLine(double eraser_mass_kg) {
  worlds::WorldSpec w = worlds::LoadWorldSpec(kData + "/worlds/wiping_board.yaml");
  worlds::MarkSpec& line = w.marks.at(0);
  line.x_m = line.y_m = line.yaw_rad = worlds::Range{};
  worlds::ObjectSpec& eraser = w.objects.at(0);
  eraser.randomize = worlds::RandomizationSpec{};
  eraser.mass_kg = eraser_mass_kg;
  const Eigen::Vector2d middle = (line.start_m + line.end_m) / 2;
  eraser.pose = Eigen::Isometry3d(Eigen::Translation3d(middle.x(), middle.y(), 0.012 + 0.015));
  return w;
}

TEST(Marks, AnErasersOwnWeightWipesNothingAndIsReadAsItsPress) {
  SimWorld w(EraserOnTheLine(0.06));
  ASSERT_EQ(w.num_marks(), 1);
  const int cells = static_cast<int>(w.mark_state(0).marked.size());
  EXPECT_EQ(cells, 45 * 3);  // 18 cm in 4 mm cells, 1.2 cm across
  for (int k = 0; k < 500; ++k) w.Step();
  EXPECT_EQ(w.mark_state(0).remaining, cells);
  EXPECT_NEAR(w.mark_press_force_n(0), 0.06 * 9.81, 0.05);
  EXPECT_DOUBLE_EQ(w.MarkReadings().at(0).remaining, 1.0);
}

TEST(Marks, PressingHarderThanTheMinimumWipesTheCellsUnderTheEraserAndNoOthers) {
  SimWorld w(EraserOnTheLine(0.5));  // 4.9 N on the board
  for (int k = 0; k < 300; ++k) w.Step();
  EXPECT_NEAR(w.mark_press_force_n(0), 0.5 * 9.81, 0.2);
  const MarkState& m = w.mark_state(0);
  const double middle_u = (m.end_m - m.start_m).norm() / 2, half_face = 0.035;
  int wiped = 0;
  for (int i = 0; i < m.cells_along; ++i) {
    const double u = (i + 0.5) * m.cell_along_m;
    for (int j = 0; j < m.cells_across; ++j) {
      const bool marked = m.marked[m.Cell(i, j)] != 0;
      wiped += !marked;
      // Cells a cell clear of the face's edge, inside and out.
      if (std::abs(u - middle_u) < half_face - m.cell_along_m) {
        EXPECT_FALSE(marked) << "cell " << i << ", " << j << " under the eraser";
      }
      if (std::abs(u - middle_u) > half_face + m.cell_along_m) {
        EXPECT_TRUE(marked) << "cell " << i << ", " << j << " beyond the eraser";
      }
    }
  }
  std::printf("wiped %d of %zu cells under a 7 cm face\n", wiped, m.marked.size());
  EXPECT_EQ(m.remaining, static_cast<int>(m.marked.size()) - wiped);
  EXPECT_NEAR(w.MarkReadings().at(0).remaining, 1.0 - double(wiped) / m.marked.size(), 1e-12);
}

TEST(Marks, TheSeedLaysTheLineOnTheBoardAndWipingIsAPureFunctionOfIt) {
  SimWorld a(worlds::LoadWorldSpec(kData + "/worlds/wiping_board.yaml"));
  SimWorld b(EraserOnTheLine(0.5));
  // Lines of every seed keep their length and lie on the board's top face.
  for (uint64_t seed = 0; seed < 20; ++seed) {
    a.Reset(seed);
    const MarkState& m = a.mark_state(0);
    EXPECT_NEAR((m.end_m - m.start_m).norm(), 0.18, 1e-9);
    for (const Eigen::Vector3d& end : {m.start_m, m.end_m}) {
      EXPECT_DOUBLE_EQ(end.z(), 0.012);
      EXPECT_LE(std::abs(end.x() - 0.56), 0.18);
      EXPECT_LE(std::abs(end.y() - 0.06), 0.13);
    }
  }
  a.Reset(1);
  const Eigen::Vector3d start1 = a.mark_state(0).start_m;
  a.Reset(2);
  EXPECT_GT((a.mark_state(0).start_m - start1).norm(), 1e-3);
  // The wiping rollout is the same every time, and the wiped cells are in
  // the hash: the same press on a line that needs more force moves every
  // body alike and wipes nothing.
  const auto first = IdleHashes(&b, 3, 200);
  EXPECT_LT(b.mark_state(0).remaining, static_cast<int>(b.mark_state(0).marked.size()));
  EXPECT_EQ(first, IdleHashes(&b, 3, 200));
  worlds::WorldSpec firm = EraserOnTheLine(0.5);
  firm.marks[0].min_force_n = 1000.0;
  SimWorld unwiped(firm);
  const auto unwiped_hashes = IdleHashes(&unwiped, 3, 200);
  EXPECT_EQ(unwiped.mark_state(0).remaining, static_cast<int>(unwiped.mark_state(0).marked.size()));
  EXPECT_EQ(unwiped.object_state(0).pose.matrix(), b.object_state(0).pose.matrix());
  EXPECT_NE(first.back(), unwiped_hashes.back());
}

}  // namespace
}  // namespace sail::server
