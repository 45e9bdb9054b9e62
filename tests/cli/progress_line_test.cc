// The CLI's progress line (solver/cli/progress.cc): the text for an atlas's counts and for a
// single disc, and the durations in it.
#include <gtest/gtest.h>

#include <string>

#include "progress.h"

namespace unfold::cli {
namespace {

TEST(ProgressLine, AtlasLineHasStageChartsFractionElapsedAndLeft) {
  Progress p;
  p.stage = Stage::kSolving;
  p.charts_done = 120;
  p.charts_queued = 383;
  p.faces_done = 250;
  p.faces_total = 1000;
  // A quarter in 12 s: 36 s left.
  EXPECT_EQ(format_progress_line(p, Progress{}, 12),
            "unfold: solving  charts 120/383  faces 25.0%  elapsed 0:12  left 0:36");
  // A report without counts (a chart's own stage report) keeps the last counts seen.
  Progress stage_only;
  stage_only.stage = Stage::kStructure;
  EXPECT_EQ(format_progress_line(stage_only, p, 12),
            "unfold: structure  charts 120/383  faces 25.0%  elapsed 0:12  left 0:36");
  // All faces laid out (packing after the charts): no estimate.
  p.stage = Stage::kPacking;
  p.faces_done = 1000;
  EXPECT_EQ(format_progress_line(p, Progress{}, 20),
            "unfold: packing  charts 120/383  faces 100.0%  elapsed 0:20");
  p.stage = Stage::kSolving;
  // Below 1% no estimate yet.
  p.faces_done = 5;
  EXPECT_EQ(format_progress_line(p, Progress{}, 3),
            "unfold: solving  charts 120/383  faces 0.5%  elapsed 0:03  left ?");
}

TEST(ProgressLine, DiscLineAsBefore) {
  Progress p;
  p.stage = Stage::kSolving;
  p.iteration = 3;
  p.energy = 0.5;
  EXPECT_EQ(format_progress_line(p, Progress{}, 1), "unfold: solving  iteration 3  energy 0.5");
  p.stage = Stage::kMetrics;
  EXPECT_EQ(format_progress_line(p, Progress{}, 1), "unfold: metrics");
}

TEST(ProgressLine, Durations) {
  EXPECT_EQ(format_duration(0), "0:00");
  EXPECT_EQ(format_duration(59.6), "1:00");
  EXPECT_EQ(format_duration(754), "12:34");
  EXPECT_EQ(format_duration(3 * 3600 + 62), "3:01:02");
  EXPECT_EQ(format_duration(-1), "?");
}

}  // namespace
}  // namespace unfold::cli
