// unfold INPUT -o OUTPUT [--preset NAME] [--options JSON|@FILE] [--stats FILE] [--threads N] [--quiet]
//        [--embed] [--draco | --no-draco] [--open-floor]
//
// Reads a mesh (unfold_io, or unfold_gltf for .gltf / .glb assets, or unfold_voxel for .vox /
// .vol volumes, whose boundary surfels are the mesh), parameterizes it
// (unfold_solver) with options from JSON (unfold_json), writes the mesh with texture
// coordinates and prints the stats JSON. A glTF asset that was read is written even when some
// of its primitives could not be parameterized (they pass through, the stats say why).
// Exit codes: 0 success, 1 output not written, 2 bad usage or options, 3 unreadable / invalid
// mesh, 4 solver failure (or an unexpected internal error). Messages on stderr start "unfold: ".
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "unfold/atlas.h"
#include "unfold/digital.h"
#include "unfold/gltf/gltf_asset.h"
#include "unfold/io/atlas_io.h"
#include "unfold/io/mesh_io.h"
#include "unfold/json/atlas_json.h"
#include "unfold/json/bounded_json.h"
#include "unfold/json/options_json.h"
#include "unfold/parameterize.h"
#include "unfold/platform/allocator.h"
#include "unfold/platform/blas_threads.h"
#include "unfold/unwrap_mesh.h"
#include "unfold/voxel/surfel_gltf.h"
#include "unfold/voxel/voxel_io.h"
#include "unfold/voxel/voxel_unwrap.h"

#ifndef UNFOLD_VERSION
#define UNFOLD_VERSION "unknown"
#endif

namespace unfold {
namespace {

using Json = nlohmann::json;

enum ExitCode {
  kExitOk = 0,
  kExitWriteFailed = 1,
  kExitUsage = 2,
  kExitBadMesh = 3,
  kExitSolverFailed = 4,
};

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void print_usage(std::FILE* to) {
  std::fprintf(
      to,
      "Usage: unfold INPUT -o OUTPUT [--preset NAME] [--options JSON|@FILE] [--stats FILE]"
      " [--quiet]\n"
      "              [--embed] [--draco | --no-draco]   (glTF output)\n"
      "              [--open-floor]                    (voxel input)\n"
      "       unfold --help | --version\n"
      "\n"
      "Computes a UV parameterization (generalized discrete conformal map) of a mesh\n"
      "and writes it as texture coordinates. A disc gets one chart (one vt per vertex);\n"
      "any other surface (closed, handles, holes, pieces, non-manifold after repair)\n"
      "gets an atlas of disc charts packed into [0,1]^2 (one vt per chart corner).\n"
      "\n"
      "  INPUT                 mesh to flatten: .obj, .off or .ply, or a glTF 2.0 asset\n"
      "                        (.gltf with its .bin and images or data URIs, .glb; Draco,\n"
      "                        quantized and sparse accessors are read)\n"
      "                        or a voxel volume: MagicaVoxel .vox, DGtal .vol (its boundary\n"
      "                        surfels, structure digital; closed objects get an atlas)\n"
      "  -o, --output OUTPUT   result: .obj (vt + f v/vt[/vn], other statements kept)\n"
      "                        or .ply (s, t vertex properties); for a glTF input .gltf\n"
      "                        (.bin and images written beside it) or .glb, with the new\n"
      "                        UVs in the first free TEXCOORD_n of every triangle primitive\n"
      "                        voxel input: .glb (the surfel mesh with TEXCOORD_0 and, for\n"
      "                        .vox, the voxel colours baked into a PNG texture), .obj, .ply\n"
      "  --open-floor          voxel input: leave out the surfels on the grid's floor (z = 0,\n"
      "                        facing down), which opens an object standing on it into a disc\n"
      "  --embed               .gltf output: buffer and images as data URIs\n"
      "  --draco, --no-draco   glTF output with or without KHR_draco_mesh_compression\n"
      "                        (default: Draco out when Draco came in)\n"
      "  --preset NAME         %s\n"
      "                        (default abf_like); same as the options key \"preset\"\n"
      "  --options JSON|@FILE  options as a JSON object, inline or read from FILE; its\n"
      "                        keys override the preset's defaults, e.g.\n"
      "                        '{\"weights\": {\"area\": 2}, \"solver\": {\"max_iterations\": "
      "50}}'\n"
      "  --stats FILE          write the statistics JSON to FILE (default and \"-\": stdout)\n"
      "  --threads N           atlas charts laid out on N threads side by side (default 0:\n"
      "                        one per core; 1: one after the other); the output is the\n"
      "                        same for every N\n"
      "  -q, --quiet           no progress display (shown only when stderr is a terminal)\n"
      "  -h, --help            show this help and exit\n"
      "  --version             show the version and exit\n"
      "\n"
      "Options document (every key optional; explicit keys override the preset):\n"
      "  {\"preset\": NAME,\n"
      "   \"weights\": {\"conformal\", \"circle\", \"boundary_length\", \"edge_length\", "
      "\"area\",\n"
      "               \"boundary_angle\": NUMBER >= 0},\n"
      "   \"structure\": \"auto|dual|triangle|quad|digital\",\n"
      "   \"digital\": {\"normal_steps\": \"auto\"|STEPS},\n"
      "   \"dual_point\": \"centroid|circumcenter|incenter\",\n"
      "   \"boundary\": \"free|riemann|fixed_circle\", \"boundary_dual_points\": "
      "\"free|midpoint\",\n"
      "   \"pins\": [{\"vertex\": INDEX, \"uv\": [U, V]}, ...],\n"
      "   \"solver\": {\"algorithm\": \"auto|lbfgs|gauss_newton\", \"max_iterations\": "
      "1..100000,\n"
      "              \"tolerance\": (0, 1), \"time_limit_s\": SECONDS (0 = none),\n"
      "              \"prevent_flips\": true|false, \"initialization\": "
      "\"auto|lscm|circle|tutte\"},\n"
      "   \"charts\": {\"max_angle_error\": RADIANS, \"max_area_distortion\": (0, 1],\n"
      "              \"max_charts\": N (0 = no limit)},   (atlas: when to split a chart)\n"
      "   \"packing\": {\"resolution\": 16..16384, \"padding\": 0..64},   (atlas texels)\n"
      "   \"overwrite\": true|false}  (glTF only: new UVs become TEXCOORD_0, the old set\n"
      "                             moves to a free slot with the materials updated)\n"
      "\n"
      "Exit status: 0 success, 1 output could not be written, 2 bad usage or options,\n"
      "3 unreadable or invalid mesh, 4 the solver failed. A glTF asset that was read\n"
      "and written exits 0; primitives that cannot be parameterized pass through.\n",
      join(preset_names()).c_str());
}

// "unfold: <message>" on stderr.
void complain(const std::string& message) {
  std::fprintf(stderr, "unfold: %s\n", message.c_str());
  std::fflush(stderr);
}

int usage_error(const std::string& message) {
  complain(message + " (see unfold --help)");
  return kExitUsage;
}

struct Args {
  std::string input;
  std::optional<std::string> output, preset, options, stats, threads_text;
  int threads = 0;  // --threads: 0 = one per core
  bool quiet = false;
  bool embed = false;
  std::optional<bool> draco;  // --draco / --no-draco
  bool open_floor = false;    // voxel input: drop the surfels on the grid's floor (z = 0, facing -z)
};

// Parses argv into *args. Returns -1 to go on, else the exit code (help/version: 0, errors: 2).
int parse_args(int argc, char** argv, Args* args) {
  // --help / --version win over everything else (before a "--").
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") break;
    if (a == "-h" || a == "--help") {
      print_usage(stdout);
      return kExitOk;
    }
    if (a == "--version") {
      std::printf("unfold %s\n", UNFOLD_VERSION);
      return kExitOk;
    }
  }
  if (argc <= 1) {
    return usage_error(
        "usage: unfold INPUT -o OUTPUT [--preset NAME] [--options JSON|@FILE] [--stats FILE] "
        "[--quiet]");
  }

  std::vector<std::string> positional;
  bool options_done = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (options_done || a.empty() || a[0] != '-' || a == "-") {
      positional.push_back(a);
      continue;
    }
    if (a == "--") {
      options_done = true;
      continue;
    }
    std::optional<std::string> inline_value;  // --name=value
    if (a.rfind("--", 0) == 0) {
      const std::size_t eq = a.find('=');
      if (eq != std::string::npos) {
        inline_value = a.substr(eq + 1);
        a.resize(eq);
      }
    }
    std::optional<std::string>* slot = nullptr;
    if (a == "-o" || a == "--output")
      slot = &args->output;
    else if (a == "--preset")
      slot = &args->preset;
    else if (a == "--options")
      slot = &args->options;
    else if (a == "--stats")
      slot = &args->stats;
    else if (a == "--threads")
      slot = &args->threads_text;

    if (slot == nullptr) {
      if (a == "-q" || a == "--quiet" || a == "--embed" || a == "--draco" || a == "--no-draco" ||
          a == "--open-floor") {
        if (inline_value) return usage_error("option '" + a + "' takes no value");
        if (a == "--open-floor") {
          args->open_floor = true;
        } else if (a == "--embed") {
          args->embed = true;
        } else if (a == "--draco" || a == "--no-draco") {
          const bool on = a == "--draco";
          if (args->draco.has_value() && *args->draco != on) {
            return usage_error("--draco and --no-draco are mutually exclusive");
          }
          args->draco = on;
        } else {
          args->quiet = true;
        }
        continue;
      }
      return usage_error("unknown option '" + a + "'");
    }
    if (slot->has_value()) return usage_error("option '" + a + "' given more than once");
    if (inline_value) {
      *slot = *inline_value;
    } else {
      if (i + 1 >= argc) return usage_error("option '" + a + "' needs a value");
      *slot = std::string(argv[++i]);
    }
  }

  if (positional.empty()) return usage_error("missing INPUT mesh file");
  if (positional.size() > 1) {
    return usage_error("unexpected argument '" + positional[1] + "' (only one INPUT is allowed)");
  }
  args->input = positional[0];
  if (!args->output) return usage_error("missing -o OUTPUT");
  if (args->output->empty()) return usage_error("-o: empty output file name");
  if (args->stats && args->stats->empty()) return usage_error("--stats: empty file name");
  if (args->threads_text) {
    const std::string& t = *args->threads_text;
    char* end = nullptr;
    const long n = t.empty() ? -1 : std::strtol(t.c_str(), &end, 10);
    if (t.empty() || *end != '\0' || n < 0 || n > 256)
      return usage_error("--threads: expected a whole number from 0 (one per core) to 256, got '" + t + "'");
    args->threads = static_cast<int>(n);
  }
  return -1;
}

std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = base.rfind('.');
  if (dot == std::string::npos) return "";
  std::string ext = base.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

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

// Builds the effective options from --preset and --options. Returns -1 or an exit code.
// With `overwrite` (glTF), the top-level key "overwrite" is taken out of the document first;
// `preset` gets the effective preset name.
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

int build_options(const Args& args, ParameterizeOptions* options, AtlasOptions* atlas,
                  bool* overwrite = nullptr, std::string* preset = nullptr,
                  bool* resolution_given = nullptr) {
  const auto& presets = preset_names();
  if (args.preset && std::find(presets.begin(), presets.end(), *args.preset) == presets.end()) {
    return usage_error("--preset: unknown preset '" + *args.preset + "' (expected one of " +
                       join(presets) + ")");
  }

  Json doc = Json::object();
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
    doc = Json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) {
      // Not JSON: let the library produce its message (line, column, key path).
      ParameterizeOptions unused;
      const Status s = parse_options(text, &unused);
      complain(s.ok() ? std::string("options: invalid JSON") : s.message());
      return kExitUsage;
    }
  }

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
  if (preset != nullptr) {
    *preset = "abf_like";
    if (doc.is_object() && doc.contains("preset") && doc["preset"].is_string()) {
      *preset = doc["preset"].get<std::string>();
    }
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
  return -1;
}

int exit_code_for_solver(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return kExitOk;
    case StatusCode::kInvalidArgument:
      return kExitUsage;  // e.g. a pin past the last vertex
    case StatusCode::kInvalidMesh:
    case StatusCode::kNotADisc:
    case StatusCode::kUnsupported:
      return kExitBadMesh;
    case StatusCode::kSolverFailed:
    case StatusCode::kCancelled:
      return kExitSolverFailed;
    case StatusCode::kIoError:
      return kExitWriteFailed;
  }
  return kExitSolverFailed;
}

// ---- progress on a terminal ----

volatile std::sig_atomic_t g_interrupted = 0;

extern "C" void on_sigint(int) { g_interrupted = 1; }  // SA_RESETHAND: a second ^C kills

// Ctrl-C cancels through the progress callback (exit 4). An ignored SIGINT (nohup, background
// jobs of a non-interactive shell) stays ignored.
void install_sigint_handler() {
  struct sigaction old;
  if (sigaction(SIGINT, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) return;
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_sigint;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
}

// One status line on stderr, rewritten with '\r', at most ~10 updates per second.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() { clear(); }

  bool update(const Progress& p) {
    if (g_interrupted) return false;  // the solver returns kCancelled
    if (!enabled_) return true;
    const auto now = std::chrono::steady_clock::now();
    if (shown_ && p.stage == last_stage_ && now - last_ < std::chrono::milliseconds(100)) {
      return true;
    }
    char line[160];
    if (p.stage == Stage::kSolving) {
      std::snprintf(line, sizeof line, "unfold: %s  iteration %d  energy %.9g", StageName(p.stage),
                    p.iteration, p.energy);
    } else {
      std::snprintf(line, sizeof line, "unfold: %s", StageName(p.stage));
    }
    std::fprintf(stderr, "\r%s\033[K", line);
    std::fflush(stderr);
    shown_ = true;
    last_stage_ = p.stage;
    last_ = now;
    return true;
  }

  // Erases the line (before any other message, and at the end).
  void clear() {
    if (!shown_) return;
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    shown_ = false;
  }

 private:
  bool enabled_;
  bool shown_ = false;
  Stage last_stage_ = Stage::kValidating;
  std::chrono::steady_clock::time_point last_{};
};

// "invalid_mesh: in.obj: face 3 repeats vertex 0": the status, naming `path` once.
std::string describe(const Status& s, const std::string& path) {
  if (s.message().find(path) != std::string::npos) return s.ToString();
  return Status(s.code(), path + ": " + s.message()).ToString();
}

bool all_finite(const std::vector<Vec2d>& uv) {
  return std::all_of(uv.begin(), uv.end(),
                     [](const Vec2d& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); });
}

// The stats JSON to --stats FILE, or to stdout; false (with the message) when it cannot be written.
bool write_stats(const Args& args, const Json& stats) {
  const std::string text = stats.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
  if (args.stats && *args.stats != "-") {
    std::ofstream out(*args.stats, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      complain(describe(IoError(std::string("cannot write statistics: ") + std::strerror(errno)), *args.stats));
      return false;
    }
    return true;
  }
  std::fwrite(text.data(), 1, text.size(), stdout);
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    complain("io_error: cannot write statistics to stdout");
    return false;
  }
  return true;
}

// glTF in, glTF out (unfold_gltf): the asset is written when it could be read, whatever
// happened to its individual primitives.
int run_gltf(const Args& args) {
  const std::string out_ext = lower_extension(*args.output);
  if (!gltf::is_gltf_path(args.input)) {
    return usage_error("output '" + *args.output + "': glTF output needs a .gltf or .glb INPUT");
  }
  if (out_ext != ".gltf" && out_ext != ".glb") {
    return usage_error("output '" + *args.output + "': a glTF input is written as .gltf or .glb");
  }
  if (args.embed && out_ext != ".gltf") return usage_error("--embed needs a .gltf OUTPUT");
  gltf::UnwrapOptions unwrap;
  if (const int code = build_options(args, &unwrap.parameterize, &unwrap.atlas, &unwrap.overwrite,
                                     &unwrap.preset);
      code >= 0) {
    return code;
  }

  StatusOr<gltf::Asset> asset = gltf::read_asset(args.input);
  if (!asset.ok()) {
    complain(describe(asset.status(), args.input));
    return kExitBadMesh;
  }

  const bool interactive = !args.quiet && isatty(STDERR_FILENO) == 1;
  install_sigint_handler();
  ProgressLine progress(interactive);
  unwrap.progress = [&progress](const Progress& p) { return progress.update(p); };
  StatusOr<Json> stats = gltf::unwrap_asset(&*asset, unwrap);
  progress.clear();
  if (!stats.ok()) {
    complain(describe(stats.status(), args.input));
    return stats.status().code() == StatusCode::kCancelled ? kExitSolverFailed : kExitBadMesh;
  }

  gltf::WriteOptions write;
  write.embed = args.embed;
  if (args.draco) write.draco = *args.draco ? gltf::DracoOutput::kOn : gltf::DracoOutput::kOff;
  if (const Status s = gltf::write_asset(*asset, *args.output, write); !s.ok()) {
    complain(describe(s, *args.output));
    return kExitWriteFailed;
  }

  if (!write_stats(args, *stats)) return kExitWriteFailed;
  if (interactive) {
    const Json& a = (*stats)["asset"];
    complain("wrote '" + *args.output + "': " + a["parameterized_primitives"].dump() + " of " +
             a["primitives"].dump() + " primitives parameterized");
  }
  return kExitOk;
}

// Voxel volume in (.vox / .vol): boundary surfels (unfold/digital.h), the digital structure,
// then a GLB (textured for .vox), OBJ or PLY of the surfel mesh (unfold/voxel/voxel_unwrap.h:
// an open disc gets one layout, anything else the atlas).
int run_voxel(const Args& args) {
  const std::string out_ext = lower_extension(*args.output);
  if (out_ext != ".glb" && out_ext != ".obj" && out_ext != ".ply") {
    return usage_error("output '" + *args.output + "': a voxel input is written as .glb, .obj or .ply");
  }
  if (args.embed || args.draco) return usage_error("--embed, --draco and --no-draco apply to glTF input only");
  voxel::VoxelUnwrapOptions unwrap_options;
  unwrap_options.open_floor = args.open_floor;
  if (const int code = build_options(args, &unwrap_options.parameterize, &unwrap_options.atlas, nullptr, nullptr,
                                     &unwrap_options.atlas_resolution_given);
      code >= 0) {
    return code;
  }

  StatusOr<voxel::VoxelModel> model = voxel::read_voxel_file(args.input);
  if (!model.ok()) {
    complain(describe(model.status(), args.input));
    return kExitBadMesh;
  }
  const bool interactive = !args.quiet && isatty(STDERR_FILENO) == 1;
  install_sigint_handler();
  ProgressLine progress(interactive);
  StatusOr<voxel::VoxelUnwrap> unwrap = voxel::unwrap_voxels(
      *model, unwrap_options, [&progress](const Progress& p) { return progress.update(p); });
  progress.clear();
  if (!unwrap.ok()) {
    complain(describe(unwrap.status(), args.input));
    return exit_code_for_solver(unwrap.status().code());
  }
  const PolygonMesh& mesh = unwrap->surfels.mesh;
  const std::optional<Atlas>& atlas = unwrap->atlas;
  const std::optional<Parameterization>& result = unwrap->disc;
  if (atlas ? !all_finite(atlas->uv) : result->uv.size() != mesh.num_vertices() || !all_finite(result->uv)) {
    complain(describe(SolverFailed("the solver returned invalid texture coordinates"), args.input));
    return kExitSolverFailed;
  }

  Status written;
  if (out_ext == ".glb") {
    StatusOr<std::string> glb =
        voxel::voxel_glb(*model, *unwrap, [&progress](const Progress& p) { return progress.update(p); });
    progress.clear();
    if (!glb.ok() && glb.status().code() == StatusCode::kCancelled) {
      complain(describe(glb.status(), args.input));
      return kExitSolverFailed;
    }
    if (!glb.ok()) {
      written = glb.status();
    } else {
      std::ofstream out(*args.output, std::ios::binary | std::ios::trunc);
      out << *glb;
      out.close();
      if (!out) written = IoError(std::string("cannot write: ") + std::strerror(errno));
    }
  } else {
    io::MeshFile file;
    file.format = out_ext == ".obj" ? io::MeshFormat::kObj : io::MeshFormat::kPly;
    file.mesh = mesh;
    if (atlas) {
      written = io::write_mesh_file_atlas(file, *atlas, *args.output);
    } else {
      written = io::write_mesh_file(file, result->uv, *args.output);
    }
  }
  if (!written.ok()) {
    complain(describe(written, *args.output));
    return kExitWriteFailed;
  }
  const Json stats_json = atlas ? atlas_stats_to_json(*atlas) : stats_to_json(*result);
  if (!write_stats(args, stats_json)) return kExitWriteFailed;
  if (interactive && atlas) {
    complain("wrote '" + *args.output + "': " + std::to_string(mesh.num_faces()) + " surfels, " +
             std::to_string(atlas->charts) + " charts");
  }
  return kExitOk;
}

int run(int argc, char** argv) {
  // One factorisation after another (and chart after chart) reuse freed memory (allocator.h).
  platform::configure_allocator();
  Args args;
  if (const int code = parse_args(argc, argv, &args); code >= 0) return code;
  if (voxel::is_voxel_path(args.input)) return run_voxel(args);
  if (args.open_floor) return usage_error("--open-floor applies to voxel input (.vox, .vol) only");
  if (gltf::is_gltf_path(*args.output) || gltf::is_gltf_path(args.input)) return run_gltf(args);
  if (args.embed || args.draco) {
    return usage_error("--embed, --draco and --no-draco apply to glTF output only");
  }

  // Cheap checks first: a typo in the output name or the options should not cost a solve.
  const std::string ext = lower_extension(*args.output);
  if (ext == ".off") {
    return usage_error("output '" + *args.output +
                       "': OFF cannot store texture coordinates (use .obj or .ply)");
  }
  if (ext != ".obj" && ext != ".ply") {
    return usage_error("output '" + *args.output + "': unknown extension '" + ext +
                       "' (expected .obj or .ply)");
  }
  ParameterizeOptions options;
  AtlasOptions atlas_options;
  if (const int code = build_options(args, &options, &atlas_options); code >= 0) return code;

  StatusOr<io::MeshFile> file = io::read_mesh_file(args.input);
  if (!file.ok()) {
    complain(describe(file.status(), args.input));
    return kExitBadMesh;
  }

  const bool interactive = !args.quiet && isatty(STDERR_FILENO) == 1;
  install_sigint_handler();
  ProgressLine progress(interactive);
  // A disc keeps the disc path (one vt per vertex); anything else becomes an atlas of disc charts.
  StatusOr<MeshUnwrap> unwrap = unwrap_mesh(
      file->mesh, options, atlas_options, [&progress](const Progress& p) { return progress.update(p); });
  progress.clear();
  if (!unwrap.ok()) {
    complain(describe(unwrap.status(), args.input));
    return exit_code_for_solver(unwrap.status().code());
  }
  const std::optional<Atlas>& atlas = unwrap->atlas;
  const std::optional<Parameterization>& result = unwrap->disc;
  // Faces the repair reoriented are written reversed (their UVs run counter-clockwise so).
  const Status written = atlas ? io::write_mesh_file_atlas(*file, *atlas, *args.output)
                               : io::write_mesh_file(*file, result->uv, *args.output);
  if (!written.ok()) {
    complain(describe(written, *args.output));
    return kExitWriteFailed;
  }

  const Json stats_json = atlas ? atlas_stats_to_json(*atlas) : stats_to_json(*result);
  if (!write_stats(args, stats_json)) return kExitWriteFailed;

  if (interactive && atlas) {
    complain("wrote '" + *args.output + "': " + std::to_string(atlas->metrics.faces) + " faces, " +
             std::to_string(atlas->charts) + " charts");
    return kExitOk;
  }
  if (interactive) {
    const Summary& s = result->summary;
    complain("wrote '" + *args.output + "': " + std::to_string(result->metrics.faces) + " faces, " +
             std::to_string(s.iterations) + " iterations, " + TerminationName(s.termination));
  }
  return kExitOk;
}

}  // namespace
}  // namespace unfold

int main(int argc, char** argv) {
  try {
    return unfold::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unfold: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "unfold: internal error (unknown exception)\n");
  }
  return unfold::kExitSolverFailed;
}
