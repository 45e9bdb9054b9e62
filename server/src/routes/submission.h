// An upload (POST /v1/jobs, /v1/parameterize) becomes a JobInput here: the multipart or raw
// body, the options, the cost checks against the server's limits and the decode, so that every
// defect of the request is a 4xx before a job exists. Includes httplib: never Eigen beside it.
#pragma once

#include <httplib.h>

#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>

#include "config.h"
#include "jobs.h"
#include "mesh_codec.h"
#include "problem.h"

namespace unfold::service {

// Decoding an upload (Draco, voxel surfels, OBJ parsing) runs on the request thread before the
// job is accepted, so that every defect of the file is a 4xx; at most `n` run at once, so memory
// and cores spent on decoding stay bounded however many clients upload.
class DecodeSlots {
 public:
  explicit DecodeSlots(int n) : free_(n) {}
  void acquire() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return free_ > 0; });
    --free_;
  }
  void release() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      ++free_;
    }
    cv_.notify_one();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  int free_;
};

// Fills *input (all but `synchronous`), *requested_format (?format=, "" = the default) and
// *upload (the mesh and its resources, for the --data-dir store) from the request; the problem
// to answer when the request is refused. The mesh's bytes are moved out of the request, not
// copied (a 1M-face OBJ is 42 MB): the raw body or the multipart parts ("mesh" and the
// resources) are left empty, and the decode reads upload->bytes in place, so the body is held
// once while it is decoded (tests/server/submission_test.cc).
std::optional<Problem> parse_submission(const ServerConfig& config, DecodeSlots& decode_slots,
                                        httplib::Request& req, JobInput* input,
                                        std::string* requested_format, MeshUpload* upload);

}  // namespace unfold::service
