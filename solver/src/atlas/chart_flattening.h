// Stage "flatten" of the atlas over all its charts (atlas.h): every chart laid out (screened
// with one linear solve first when the options differ from the lscm preset), judged, and what
// folds or distorts split, or taken apart when it is a merged chart, until every chart passes.
#pragma once

#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "atlas/charts.h"
#include "atlas/flatten_chart.h"
#include "mesh/repair.h"
#include "unfold/atlas.h"
#include "unfold/parameterize.h"

namespace unfold::internal {

class ChartFlattening {
 public:
  // A chart to lay out.
  struct Todo {
    internal::Chart chart;
    bool screened = false;
    int node = -1;  // in the merge forest, -1 for the pieces of a split
    std::shared_ptr<ChartLayout> screen_layout;  // the screening layout it passed, if any
  };
  struct Verdict {
    bool invalid = false, distorted = false;
  };

  // screen_options: the lscm preset; total: the charts so far (the merge forest's roots).
  ChartFlattening(const RepairedMesh& r, ChartGrower& grower, bool digital,
                  const ParameterizeOptions& chart_options,
                  const ParameterizeOptions& screen_options, const AtlasOptions& atlas_options,
                  const ProgressCallback& progress, int total);

  // Whether charts are screened (not on digital surfaces: the lscm preset takes the dual
  // structure, which sees the staircase).
  bool screen() const { return screen_; }
  const ParameterizeOptions& options_for(bool screening) const {
    return screening ? screen_options_ : chart_options_;
  }
  // Lays out charts one at a time (the second round's merges).
  Flattener& serial_flattener() { return *serial_flattener_; }

  // Folds, overlaps or slivers make a layout invalid; distortion beyond the chart options (the
  // screening map gets kScreenAreaSlack more), or a merged chart too long for the atlas, distorted.
  Verdict judge(const StatusOr<ChartLayout>& layout, bool screening, bool merged) const;

  // Lays out every chart of `todo` into *done: screening first, then the chart options; a
  // merged chart (a node of `forest` with children) that fails falls back to its children
  // (those with a layout in `known`, by node, are taken as they are), any other is split.
  Status flatten_all(std::deque<Todo> todo, const internal::ChartMerges& forest,
                     std::unordered_map<int, ChartLayout>* known, std::vector<ChartLayout>* done);

  // The atlas notes' counts.
  int total = 0, split_distortion = 0, split_invalid = 0, unmerged = 0;

 private:
  bool chart_tick();
  void run_tasks(const std::vector<std::function<void()>>& tasks);
  // The job's counts (Progress::charts_done ..) added to a report; under progress_mutex_.
  Progress with_counts(Progress p) const;
  // A chart's final layout: counted, and its faces marked laid out; under progress_mutex_.
  void count_done(const std::vector<int>& faces);

  const RepairedMesh& r_;
  ChartGrower& grower_;
  const bool digital_;
  ParameterizeOptions chart_options_;
  const ParameterizeOptions& screen_options_;
  const AtlasOptions& atlas_options_;
  const ChartOptions& co_;
  bool screen_ = false;
  double total_area_ = 0;
  // One flattener (its scratch arrays span the mesh) per chart laid out at a time; progress
  // reports from charts laid out side by side reach the caller one at a time.
  std::mutex progress_mutex_;
  // The job's counts for the reports (under progress_mutex_): charts laid out, charts of the
  // current wave and the queue not laid out yet, faces laid out (each once) of all of them.
  int charts_done_ = 0, charts_outstanding_ = 0;
  long long faces_done_ = 0;
  std::vector<char> face_laid_out_;
  ProgressCallback counted_progress_;  // the caller's, with the counts (progress_mutex_ held)
  ProgressCallback serial_progress_;
  FlattenerPool flatteners_;  // the charts laid out as tasks
  // Single faces and planar charts are laid out without a solve (and without a report): the
  // tasks tick this, under progress_mutex_, so that 18k voxel charts still report every ~50 ms.
  ProgressTicker chart_ticker_;
  std::unique_ptr<Flattener> serial_flattener_;
};

}  // namespace unfold::internal
