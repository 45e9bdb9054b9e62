// --data-dir: accepted jobs and finished results on disk, so that they survive a restart.
//
// Layout: DIR/jobs/<id>/job.json (the record), input.bin (the mesh bytes as uploaded), res-<n>
// (a .gltf's further parts), and once succeeded result.bin (the default-format result) and, for
// an OBJ / OFF / PLY disc, uv.bin (the UVs, for results in other formats), for an atlas or voxel
// result result-<format>.bin (the result in every format, encoded when it was solved). Every
// file is written to a temporary name and renamed into place, job.json last: a job exists on
// disk once its job.json does, and a crash mid-write leaves the previous record. A job whose
// record says queued or running is queued again at start; a job stopped by a shutdown keeps its
// queued record.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mesh_codec.h"
#include "problem.h"
#include "unfold/status.h"

namespace unfold::service {

// One job as read back from disk.
struct StoredJob {
  std::string id;
  bool final = false;     // succeeded / failed / canceled
  std::string status;     // JobStatusName
  MeshUpload upload;
  std::string options_text;
  std::string preset;
  std::string idempotency_key;
  std::size_t payload_hash = 0;
  std::chrono::system_clock::time_point created, started, finished;
  std::optional<Problem> error;
  nlohmann::json stats;
  std::optional<EncodedAsset> result;
  std::vector<Vec2d> uv;
  std::map<std::string, EncodedAsset> encoded;  // an atlas or voxel result in every format
};

// What a job record holds besides its input.
struct StoredState {
  std::string status;
  std::chrono::system_clock::time_point created, started, finished;
  const Problem* error = nullptr;
  const nlohmann::json* stats = nullptr;
  const EncodedAsset* result = nullptr;
  const std::vector<Vec2d>* uv = nullptr;  // OBJ / OFF / PLY disc
  const std::map<std::string, EncodedAsset>* encoded = nullptr;  // atlas / voxel: every format
};

// A disc's UVs as stored (--data-dir uv.bin, Redis): two native doubles a vertex.
std::string EncodeUv(const std::vector<Vec2d>& uv);
// False when `bytes` is not a whole number of UVs.
bool DecodeUv(const std::string& bytes, std::vector<Vec2d>* uv);

class JobStore {
 public:
  // Creates DIR/jobs when missing; kIoError when DIR cannot be used.
  static StatusOr<std::unique_ptr<JobStore>> Open(const std::string& dir);

  // An accepted job: its input files, then its record (status queued).
  Status save_accepted(const std::string& id, const MeshUpload& upload,
                       const std::string& options_text, const std::string& preset,
                       const std::string& idempotency_key, std::size_t payload_hash,
                       std::chrono::system_clock::time_point created);
  // A job's new state (result files first, then the record).
  Status save_state(const std::string& id, const StoredState& state);
  // Deletes the job's folder (evicted or deleted).
  void remove(const std::string& id);
  // Every job on disk, oldest first. Folders without a readable record are removed and named in
  // *skipped.
  std::vector<StoredJob> load(std::vector<std::string>* skipped);

 private:
  explicit JobStore(std::string dir) : dir_(std::move(dir)) {}
  std::string job_dir(const std::string& id) const;
  const std::string dir_;
};

}  // namespace unfold::service
