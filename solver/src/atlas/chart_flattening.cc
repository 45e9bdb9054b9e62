// Flattening the atlas's charts, see chart_flattening.h.
#include "atlas/chart_flattening.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <optional>
#include <tuple>

#include "atlas/pack.h"
#include "trace.h"

namespace unfold::internal {
namespace {

// The linear screening map ignores area: it gets this much more area distortion.
constexpr double kScreenAreaSlack = 0.1;
constexpr double kMinAreaScale = 1e-4;
// A merged chart may be at most this long (packed_extent, at 3D scale) relative to the square
// root of the mesh's surface area (the side of a square atlas filled to 64% is 1.25 of it),
// unless it is less than kLongAspect times longer than wide (a plate with its hole).
constexpr double kMaxExtent = 1.0;
constexpr double kLongAspect = 2.0;

// The fields that make two option sets solve the same problem.
std::tuple<double, double, double, double, double, double, int, int, int, int> options_to_compare(
    const ParameterizeOptions& o) {
  const EnergyWeights& w = o.weights;
  return {w.conformal,
          w.circle,
          w.boundary_length,
          w.edge_length,
          w.area,
          w.boundary_angle,
          static_cast<int>(o.structure),
          static_cast<int>(o.dual_point),
          static_cast<int>(o.boundary),
          static_cast<int>(o.boundary_dual)};
}

}  // namespace

ChartFlattening::ChartFlattening(const RepairedMesh& r, ChartGrower& grower, bool digital,
                                 const ParameterizeOptions& chart_options,
                                 const ParameterizeOptions& screen_options,
                                 const AtlasOptions& atlas_options,
                                 const ProgressCallback& progress, int total_charts)
    : total(total_charts),
      r_(r),
      grower_(grower),
      digital_(digital),
      chart_options_(chart_options),
      screen_options_(screen_options),
      atlas_options_(atlas_options),
      co_(atlas_options.charts),
      face_laid_out_(grower.face_areas().size(), 0),
      counted_progress_(!progress ? ProgressCallback{}
                                  : ProgressCallback([this, &progress](const Progress& p) {
                                      return progress(with_counts(p));
                                    })),
      serial_progress_(!progress ? ProgressCallback{} : ProgressCallback([this](const Progress& p) {
        std::lock_guard<std::mutex> lock(progress_mutex_);
        return counted_progress_(p);
      })),
      flatteners_([this] {
        return std::make_unique<Flattener>(
            r_, grower_, digital_, chart_options_.digital.min_tangent_cos, serial_progress_);
      }),
      chart_ticker_(counted_progress_, Stage::kCharting),
      serial_flattener_(std::make_unique<Flattener>(
          r, grower, digital, chart_options.digital.min_tangent_cos, serial_progress_)) {
  screen_ = !digital && options_to_compare(chart_options_) != options_to_compare(screen_options_);
  for (double a : grower_.face_areas()) total_area_ += a;
  // Charts that passed their screening solve without the fold safeguard: where the preset's
  // minimum folds or distorts, the screening layout is kept if it meets the limits itself (on
  // 2CylinderEngine the safeguard restarts took 0.6 s for 19 charts).
  if (screen_) chart_options_.solver.fold_safeguard = false;
}

Progress ChartFlattening::with_counts(Progress p) const {
  p.charts_done = charts_done_;
  p.charts_queued = charts_done_ + charts_outstanding_;
  p.faces_done = faces_done_;
  p.faces_total = static_cast<long long>(face_laid_out_.size());
  return p;
}

void ChartFlattening::count_done(const std::vector<int>& faces) {
  ++charts_done_;
  charts_outstanding_ = std::max(0, charts_outstanding_ - 1);
  for (int f : faces) {
    if (f < 0 || static_cast<std::size_t>(f) >= face_laid_out_.size() || face_laid_out_[f])
      continue;
    face_laid_out_[f] = 1;
    ++faces_done_;
  }
}

bool ChartFlattening::chart_tick() {
  std::lock_guard<std::mutex> lock(progress_mutex_);
  return chart_ticker_.tick();
}

void ChartFlattening::run_tasks(const std::vector<std::function<void()>>& tasks) {
  if (atlas_options_.run_tasks && tasks.size() > 1) {
    atlas_options_.run_tasks(tasks);
  } else {
    for (const auto& task : tasks) task();
  }
}

ChartFlattening::Verdict ChartFlattening::judge(const StatusOr<ChartLayout>& layout, bool screening,
                                                bool merged) const {
  Verdict v;
  v.invalid = !layout.ok();
  if (!layout.ok()) return v;
  const Metrics& mt = layout->judged;
  v.invalid = mt.flipped_faces > 0 || mt.overlapping_faces > 0 ||
              layout->min_area_scale < kMinAreaScale || layout->copies_meet;
  // The linear screening map ignores area; the nonlinear presets recover about 0.05-0.1 of
  // area ratio on the same chart, so screening allows that much more.
  const double area_limit =
      std::min(1.0, co_.max_area_distortion + (screening ? kScreenAreaSlack : 0.0));
  v.distorted =
      mt.angle_error_mean_rad > co_.max_angle_error || 1 - mt.area_ratio_mean > area_limit;
  // A chart too long for the atlas (a strip over roof, hood and front) would bound the packing
  // scale by itself: taken apart like a distorted one.
  // (Not a compact one, a plate with its hole: only charts kLongAspect times longer than wide.)
  if (merged) {
    const internal::ChartAxis ax = internal::chart_axis(layout->uv);
    if (ax.length > kMaxExtent * std::sqrt(total_area_) && ax.length >= kLongAspect * ax.width)
      v.distorted = true;
  }
  return v;
}

Status ChartFlattening::flatten_all(std::deque<Todo> todo, const internal::ChartMerges& forest,
                                    std::unordered_map<int, ChartLayout>* known,
                                    std::vector<ChartLayout>* done) {
  // A chart not laid out yet gets its screening layout first (a single face needs none).
  auto screens = [](const Todo& item) { return !item.screened && item.chart.faces.size() > 1; };
  // In waves: every chart of the queue is laid out (side by side through
  // AtlasOptions::run_tasks when the caller gives one), then judged in queue order; what the
  // judging queues, the real solves of screened charts first, is the next wave. The waves,
  // and so the result, do not depend on how the tasks ran.
  while (!todo.empty()) {
    std::vector<Todo> wave(std::make_move_iterator(todo.begin()),
                           std::make_move_iterator(todo.end()));
    todo.clear();
    std::vector<std::optional<StatusOr<ChartLayout>>> layouts(wave.size());
    // Charts whose layout a task already counted as final (the same verdict as below).
    std::vector<char> counted(wave.size(), 0);

    // Largest charts first, so that side by side no large chart starts last.
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < wave.size(); ++i)
      if (!(wave[i].node >= 0 && known != nullptr && known->count(wave[i].node)))
        order.push_back(i);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return wave[a].chart.faces.size() > wave[b].chart.faces.size();
    });
    {
      // The charts this wave lays out (a known layout was counted when it was laid out).
      std::lock_guard<std::mutex> lock(progress_mutex_);
      charts_outstanding_ = static_cast<int>(order.size());
    }
    std::vector<std::function<void()>> tasks;
    for (std::size_t i : order) {
      const bool screening = screens(wave[i]);
      tasks.push_back([&, i, screening] {
        if (!chart_tick()) {
          layouts[i] = StatusOr<ChartLayout>(Cancelled("cancelled while charting"));
          return;
        }
        FlattenerPool::Lease f = flatteners_.lease();
        layouts[i] = f->flatten(wave[i].chart, screening ? screen_options_ : chart_options_);
        // Final already when the judging below will keep it as it is: for the progress counts.
        const StatusOr<ChartLayout>& layout = *layouts[i];
        if (layout.ok() && (!screening || layout->projected)) {
          const bool merged = wave[i].node >= 0 && forest.children[wave[i].node][0] >= 0;
          const Verdict v = judge(layout, screening, merged);
          if (!v.invalid && !v.distorted) {
            std::lock_guard<std::mutex> lock(progress_mutex_);
            count_done(wave[i].chart.faces);
            counted[i] = 1;
          }
        }
      });
    }
    run_tasks(tasks);
    std::deque<Todo> next;  // queued to the front: the real solves, in wave order
    for (std::size_t i = 0; i < wave.size(); ++i) {
      Todo& item = wave[i];
      if (!layouts[i]) {
        auto it = known != nullptr ? known->find(item.node) : decltype(known->end()){};
        if (known == nullptr || it == known->end())
          return SolverFailed("AtlasOptions::run_tasks returned before running every task");
        done->push_back(std::move(it->second));  // counted when it was laid out
        known->erase(it);
        continue;
      }
      StatusOr<ChartLayout>& layout = *layouts[i];
      const std::size_t num_faces = item.chart.faces.size();
      const bool screening = screens(item);
      if (!layout.ok() && layout.status().code() == StatusCode::kCancelled) return layout.status();
      const bool merged = item.node >= 0 && forest.children[item.node][0] >= 0;
      const Verdict v = judge(layout, screening, merged);
      // A chart whose screening layout folds is split at once (a merged one taken apart): the
      // nonlinear solve would have to start from a Tutte embedding (the injectivity safeguard),
      // and on 2CylinderEngine those layouts cost 4 s for 237 charts and ended at 0.3-1.0 rad
      // of angle error in 163 of them, split anyway.
      const bool may_split =
          num_faces > 1 &&
          (v.invalid || (v.distorted && (co_.max_charts == 0 || total < co_.max_charts)));
      if (internal::trace_enabled() && may_split && layout.ok())
        std::fprintf(stderr,
                     "[unfold] %s fail%s: %zu faces, flips %d overlaps %d min_area %.2g angle %.3f "
                     "area %.3f extent %.2f\n",
                     screening ? "screen" : "solve", merged ? " merged" : "", num_faces,
                     layout->judged.flipped_faces, layout->judged.overlapping_faces,
                     layout->min_area_scale, layout->judged.angle_error_mean_rad,
                     layout->judged.area_ratio_mean,
                     internal::packed_extent(layout->uv) / std::sqrt(total_area_));
      // (Only a layout of the same structure: an explicit "quad" stays quad.)
      if (may_split && item.screen_layout && layout.ok() &&
          item.screen_layout->result.summary.structure == layout->result.summary.structure) {
        const Verdict sv = judge(StatusOr<ChartLayout>(*item.screen_layout), false, merged);
        if (internal::trace_enabled())
          std::fprintf(stderr, "[unfold] screening layout instead: invalid %d distorted %d\n",
                       sv.invalid, sv.distorted);
        if (!sv.invalid && !sv.distorted) {
          {
            std::lock_guard<std::mutex> lock(progress_mutex_);
            if (!counted[i]) count_done(item.chart.faces);
          }
          done->push_back(std::move(*item.screen_layout));
          continue;
        }
      }
      if (may_split && merged) {
        total += 1;
        ++unmerged;
        for (int child : forest.children[item.node])
          todo.push_back({forest.chart(child), !screen_, child, nullptr});
        continue;
      }
      if (may_split) {
        std::vector<std::vector<int>> pieces = grower_.split(item.chart.faces);
        if (pieces.size() > 1) {
          total += static_cast<int>(pieces.size()) - 1;
          (v.invalid ? split_invalid : split_distortion) += 1;
          for (auto& p : pieces) todo.push_back({{std::move(p), {}}, !screen_, -1, nullptr});
          continue;
        }
      }
      // Passed: now the real solve (a projected planar chart is already its exact minimum).
      if (screening && !layout->projected) {
        next.push_back({std::move(item.chart), true, item.node,
                        std::make_shared<ChartLayout>(std::move(layout).value())});
        continue;
      }
      if (!layout.ok()) return layout.status();
      {
        std::lock_guard<std::mutex> lock(progress_mutex_);
        if (!counted[i]) count_done(item.chart.faces);
      }
      done->push_back(std::move(layout).value());
    }
    for (auto it = next.rbegin(); it != next.rend(); ++it) todo.push_front(std::move(*it));
  }
  // One report with the final counts (the last charts may have been counted after the last one).
  if (serial_progress_ && !serial_progress_(Progress{Stage::kCharting, 0, 0}))
    return Cancelled("cancelled while charting");
  return Status::Ok();
}

}  // namespace unfold::internal
