#include "job_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "unfold/json/bounded_json.h"

namespace unfold::service {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using Clock = std::chrono::system_clock;

long long to_ms(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
}
Clock::time_point from_ms(long long ms) {
  return Clock::time_point(std::chrono::duration_cast<Clock::duration>(std::chrono::milliseconds(ms)));
}

// Writes `bytes` to path.tmp, flushes it to disk and renames it to path.
Status write_atomic(const fs::path& path, const std::string& bytes) {
  const std::string tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return IoError("cannot write '" + tmp + "': " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      return IoError("cannot write '" + tmp + "': " + why);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    return IoError("cannot write '" + tmp + "': " + std::strerror(errno));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return IoError("cannot rename '" + tmp + "': " + ec.message());
  return Status::Ok();
}

bool read_all(const fs::path& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  *out = s.str();
  return !in.bad();
}


}  // namespace

std::string EncodeUv(const std::vector<Vec2d>& uv) {
  std::string out(uv.size() * 2 * sizeof(double), '\0');
  for (std::size_t i = 0; i < uv.size(); ++i) {
    std::memcpy(&out[i * 2 * sizeof(double)], uv[i].data(), 2 * sizeof(double));
  }
  return out;
}

bool DecodeUv(const std::string& bytes, std::vector<Vec2d>* uv) {
  if (bytes.size() % (2 * sizeof(double)) != 0) return false;
  uv->resize(bytes.size() / (2 * sizeof(double)));
  for (std::size_t i = 0; i < uv->size(); ++i) {
    std::memcpy((*uv)[i].data(), &bytes[i * 2 * sizeof(double)], 2 * sizeof(double));
  }
  return true;
}

StatusOr<std::unique_ptr<JobStore>> JobStore::Open(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "jobs", ec);
  if (ec) return IoError("--data-dir '" + dir + "': " + ec.message());
  const fs::path probe = fs::path(dir) / "jobs" / ".probe";
  if (Status s = write_atomic(probe, "ok"); !s.ok()) {
    return IoError("--data-dir '" + dir + "' is not writable: " + s.message());
  }
  fs::remove(probe, ec);
  return std::unique_ptr<JobStore>(new JobStore(dir));
}

std::string JobStore::job_dir(const std::string& id) const {
  return (fs::path(dir_) / "jobs" / id).string();
}

Status JobStore::save_accepted(const std::string& id, const MeshUpload& upload,
                               const std::string& options_text, const std::string& preset,
                               const std::string& idempotency_key, std::size_t payload_hash,
                               Clock::time_point created) {
  const fs::path dir = job_dir(id);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return IoError("cannot create '" + dir.string() + "': " + ec.message());
  if (Status s = write_atomic(dir / "input.bin", upload.bytes); !s.ok()) return s;
  Json resources = Json::array();
  int n = 0;
  for (const auto& [name, data] : upload.resources) {
    const std::string file = "res-" + std::to_string(n++);
    if (Status s = write_atomic(dir / file, data); !s.ok()) return s;
    resources.push_back({{"name", name}, {"file", file}});
  }
  const Json record = {
      {"version", 1},
      {"id", id},
      {"status", "queued"},
      {"created_ms", to_ms(created)},
      {"input",
       {{"filename", upload.filename},
        {"content_type", upload.content_type},
        {"resources", resources},
        {"options", options_text},
        {"preset", preset},
        {"idempotency_key", idempotency_key},
        {"payload_hash", static_cast<std::uint64_t>(payload_hash)}}}};
  // The input record is kept beside job.json so that save_state can rewrite job.json alone.
  if (Status s = write_atomic(dir / "input.json", record.dump()); !s.ok()) return s;
  return write_atomic(dir / "job.json", record.dump());
}

Status JobStore::save_state(const std::string& id, const StoredState& state) {
  const fs::path dir = job_dir(id);
  std::string input_text;
  if (!read_all(dir / "input.json", &input_text)) {
    return IoError("job " + id + ": no input record in '" + dir.string() + "'");
  }
  Status depth;
  Json record = parse_json_bounded(input_text, kMaxRecordDepth, &depth);
  if (!record.is_object()) return IoError("job " + id + ": unreadable input record");
  record["status"] = state.status;
  record["created_ms"] = to_ms(state.created);
  if (state.started != Clock::time_point{}) record["started_ms"] = to_ms(state.started);
  if (state.finished != Clock::time_point{}) record["finished_ms"] = to_ms(state.finished);
  if (state.error != nullptr) record["error"] = ProblemRecord(*state.error);
  if (state.stats != nullptr) record["stats"] = *state.stats;
  if (state.result != nullptr) {
    if (Status s = write_atomic(dir / "result.bin", state.result->bytes); !s.ok()) return s;
    record["result"] = {{"format", state.result->format},
                        {"content_type", state.result->content_type},
                        {"file", "result.bin"}};
  }
  if (state.uv != nullptr) {
    if (Status s = write_atomic(dir / "uv.bin", EncodeUv(*state.uv)); !s.ok()) return s;
    record["uv"] = {{"file", "uv.bin"}, {"count", state.uv->size()}};
  }
  if (state.encoded != nullptr) {
    Json results = Json::array();
    for (const auto& [format, asset] : *state.encoded) {
      const std::string file = "result-" + format + ".bin";
      if (Status s = write_atomic(dir / file, asset.bytes); !s.ok()) return s;
      results.push_back({{"format", format}, {"content_type", asset.content_type}, {"file", file}});
    }
    record["results"] = results;
  }
  return write_atomic(dir / "job.json", record.dump(-1, ' ', false, Json::error_handler_t::replace));
}

void JobStore::remove(const std::string& id) {
  std::error_code ec;
  fs::remove_all(job_dir(id), ec);
}

std::vector<StoredJob> JobStore::load(std::vector<std::string>* skipped) {
  std::vector<StoredJob> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(fs::path(dir_) / "jobs", ec)) {
    if (!entry.is_directory()) continue;
    const fs::path dir = entry.path();
    const std::string name = dir.filename().string();
    std::string text;
    Json r;
    Status depth;
    if (read_all(dir / "job.json", &text)) r = parse_json_bounded(text, kMaxRecordDepth, &depth);
    auto bad = [&](const std::string& why) {
      skipped->push_back(name + ": " + why);
      fs::remove_all(dir, ec);
    };
    if (!r.is_object() || !r.contains("input") || !r["input"].is_object()) {
      bad("no readable job.json (interrupted before the job was accepted)");
      continue;
    }
    try {
      StoredJob job;
      job.id = r.at("id").get<std::string>();
      if (job.id != name) {
        bad("job.json names another job");
        continue;
      }
      job.status = r.at("status").get<std::string>();
      job.final = job.status == "succeeded" || job.status == "failed" || job.status == "canceled";
      const Json& in = r["input"];
      job.upload.filename = in.value("filename", "");
      job.upload.content_type = in.value("content_type", "");
      if (!read_all(dir / "input.bin", &job.upload.bytes)) {
        bad("input.bin is missing");
        continue;
      }
      bool resources_ok = true;
      for (const Json& res : in.value("resources", Json::array())) {
        std::string data;
        if (!read_all(dir / res.at("file").get<std::string>(), &data)) resources_ok = false;
        job.upload.resources[res.at("name").get<std::string>()] = std::move(data);
      }
      if (!resources_ok) {
        bad("an input part is missing");
        continue;
      }
      job.options_text = in.value("options", "");
      job.preset = in.value("preset", "abf_like");
      job.idempotency_key = in.value("idempotency_key", "");
      job.payload_hash = static_cast<std::size_t>(in.value("payload_hash", std::uint64_t{0}));
      job.created = from_ms(r.value("created_ms", 0LL));
      if (r.contains("started_ms")) job.started = from_ms(r["started_ms"].get<long long>());
      if (r.contains("finished_ms")) job.finished = from_ms(r["finished_ms"].get<long long>());
      if (r.contains("error") && r["error"].is_object()) job.error = ProblemFromRecord(r["error"]);
      if (r.contains("stats")) job.stats = r["stats"];
      if (job.status == "succeeded") {
        const Json& res = r.at("result");
        EncodedAsset asset;
        asset.format = res.at("format").get<std::string>();
        asset.content_type = res.at("content_type").get<std::string>();
        if (!read_all(dir / res.at("file").get<std::string>(), &asset.bytes)) {
          bad("result.bin is missing");
          continue;
        }
        job.result = std::move(asset);
        if (r.contains("uv")) {
          std::string bytes;
          const std::size_t count = r["uv"].at("count").get<std::size_t>();
          if (!read_all(dir / r["uv"].at("file").get<std::string>(), &bytes) ||
              !DecodeUv(bytes, &job.uv) || job.uv.size() != count) {
            bad("uv.bin is missing or truncated");
            continue;
          }
        }
      }
      if (job.status == "succeeded" && r.contains("results")) {
        bool results_ok = true;
        for (const Json& res : r["results"]) {
          EncodedAsset asset;
          asset.format = res.at("format").get<std::string>();
          asset.content_type = res.at("content_type").get<std::string>();
          if (!read_all(dir / res.at("file").get<std::string>(), &asset.bytes)) results_ok = false;
          job.encoded[asset.format] = std::move(asset);
        }
        if (!results_ok) {
          bad("a result file is missing");
          continue;
        }
      }
      out.push_back(std::move(job));
    } catch (const std::exception& e) {
      bad(std::string("unreadable job.json: ") + e.what());
    }
  }
  std::sort(out.begin(), out.end(), [](const StoredJob& a, const StoredJob& b) {
    return a.created != b.created ? a.created < b.created : a.id < b.id;
  });
  return out;
}

}  // namespace unfold::service
