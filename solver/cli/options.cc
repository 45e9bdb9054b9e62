#include "options.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <exception>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "report.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/bounded_json.h"
#include "unfold/json/options_json.h"
#include "unfold/platform/blas_threads.h"

namespace unfold::cli {
namespace {

using Json = nlohmann::json;

bool read_text_file(const std::string& path, std::string* text, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = std::strerror(errno);
    return false;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) {
    *error = "read error";
    return false;
  }
  *text = buffer.str();
  return true;
}

// The atlas's chart tasks on `threads` threads (0: one per core), the calling one among them,
// each solving with one BLAS and one OpenMP thread; none (one after the other) for 1, or when
// the BLAS is not safe to call from several threads (openblas-serial).
TaskRunner task_runner(int threads) {
  static const bool blas_thread_safe = platform::configure_blas().thread_safe;
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (threads <= 1 || !blas_thread_safe) return {};
  return [threads](const std::vector<std::function<void()>>& tasks) {
    std::atomic<std::size_t> next{0};
    std::mutex failure_mutex;
    std::exception_ptr failure;  // the first task that threw (std::bad_alloc ...), rethrown here
    auto work = [&] {
      platform::configure_solver_thread();
      for (std::size_t i = next++; i < tasks.size(); i = next++) {
        try {
          tasks[i]();
        } catch (...) {
          std::lock_guard<std::mutex> lock(failure_mutex);
          if (!failure) failure = std::current_exception();
        }
      }
    };
    std::vector<std::thread> helpers;
    const std::size_t n = std::min(static_cast<std::size_t>(threads), tasks.size());
    for (std::size_t k = 1; k < n; ++k) helpers.emplace_back(work);
    work();
    for (std::thread& t : helpers) t.join();
    if (failure) std::rethrow_exception(failure);
  };
}

// The --options document (an empty object without one) into *doc: -1, or the exit code with the
// message written.
int read_options_doc(const Args& args, Json* doc) {
  *doc = Json::object();
  if (args.options) {
    std::string text = *args.options;
    if (!text.empty() && text[0] == '@') {
      const std::string path = text.substr(1);
      std::string error;
      if (!read_text_file(path, &text, &error)) {
        return usage_error("--options: cannot read '" + path + "': " + error);
      }
    }
    if (const Status s = check_json_depth(text, kMaxOptionsDepth, "options"); !s.ok()) {
      complain(s.message());
      return kExitUsage;
    }
    *doc = Json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (doc->is_discarded()) {
      // Not JSON: let the library produce its message (line, column, key path).
      ParameterizeOptions unused;
      const Status s = parse_options(text, &unused);
      complain(s.ok() ? std::string("options: invalid JSON") : s.message());
      return kExitUsage;
    }
  }
  return -1;
}

}  // namespace

bool repack_requested(const Args& args) {
  if (args.repack) return true;
  if (!args.options) return false;
  // Quietly: build_options reads the document again and reports what is wrong with it.
  std::string text = *args.options;
  if (!text.empty() && text[0] == '@') {
    std::string error;
    if (!read_text_file(text.substr(1), &text, &error)) return false;
  }
  if (!check_json_depth(text, kMaxOptionsDepth, "options").ok()) return false;
  const Json doc = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  return doc.is_object() && doc.value("mode", Json()) == "repack";
}

int build_options(const Args& args, ParameterizeOptions* options, AtlasOptions* atlas,
                  bool* overwrite, std::string* preset, bool* resolution_given,
                  RepackRequest* repack, bool* bake) {
  const auto& presets = preset_names();
  if (args.preset && std::find(presets.begin(), presets.end(), *args.preset) == presets.end()) {
    return usage_error("--preset: unknown preset '" + *args.preset + "' (expected one of " +
                       join(presets) + ")");
  }

  Json doc;
  if (const int code = read_options_doc(args, &doc); code >= 0) return code;

  if (args.preset && doc.is_object()) {
    auto it = doc.find("preset");
    if (it != doc.end()) {
      if (!(it->is_string() && it->get<std::string>() == *args.preset)) {
        complain("--preset " + *args.preset + " conflicts with options.preset " +
                 it->dump(-1, ' ', false, Json::error_handler_t::replace) +
                 " in --options (give the preset once)");
        return kExitUsage;
      }
    } else {
      doc["preset"] = *args.preset;
    }
  }

  if (overwrite != nullptr && doc.is_object()) {
    auto it = doc.find("overwrite");
    if (it != doc.end()) {
      if (!it->is_boolean()) {
        complain("options.overwrite: must be true or false");
        return kExitUsage;
      }
      *overwrite = it->get<bool>();
      doc.erase(it);
    }
  }
  if (doc.is_object() && doc.contains("bake")) {
    const Json& b = doc["bake"];
    if (!b.is_boolean()) {
      complain("options.bake: must be true or false");
      return kExitUsage;
    }
    if (bake == nullptr && b.get<bool>()) {
      complain("options.bake: applies to glTF input unwrapped with \"overwrite\": true only");
      return kExitUsage;
    }
    if (bake != nullptr) *bake = b.get<bool>();
    doc.erase("bake");
  }
  if (args.bake) {
    if (bake == nullptr) {
      complain("--bake: applies to glTF input unwrapped with \"overwrite\": true only");
      return kExitUsage;
    }
    *bake = true;
  }
  if (bake != nullptr && *bake && !(overwrite != nullptr && *overwrite)) {
    complain(std::string(args.bake ? "--bake" : "options.bake") +
             ": needs \"overwrite\": true in --options (the baked textures follow the new UVs "
             "in TEXCOORD_0)");
    return kExitUsage;
  }
  if (preset != nullptr) {
    *preset = "abf_like";
    if (doc.is_object() && doc.contains("preset") && doc["preset"].is_string()) {
      *preset = doc["preset"].get<std::string>();
    }
  }
  RepackRequest request;
  if (doc.is_object()) {
    if (args.repack) {
      if (doc.contains("mode") && doc["mode"] != "repack") {
        complain("--repack conflicts with options.mode " + doc["mode"].dump(-1, ' ', false, Json::error_handler_t::replace) +
                 " in --options (give the mode once)");
        return kExitUsage;
      }
      doc["mode"] = "repack";
    }
    if (const Status s = take_repack_keys(&doc, &request); !s.ok()) {
      complain(s.message());
      return kExitUsage;
    }
  }
  if (request.repack && repack == nullptr) {
    complain("options.mode: repack applies to mesh (.obj with vt) and glTF input only");
    return kExitUsage;
  }
  if (resolution_given != nullptr) {
    *resolution_given = doc.is_object() && doc.contains("packing") && doc["packing"].is_object() &&
                        doc["packing"].contains("resolution");
  }
  const Status s = parse_atlas_options(doc, options, atlas);
  if (!s.ok()) {
    complain(s.code() == StatusCode::kInvalidArgument ? s.message() : s.ToString());
    return kExitUsage;
  }
  atlas->run_tasks = task_runner(args.threads);
  if (repack != nullptr) {
    request.options.packing = atlas->packing;
    *repack = request;
  }
  return -1;
}

}  // namespace unfold::cli
