#include "args.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>

#include "report.h"
#include "unfold/parameterize.h"
#include "unfold/uvimage/uv_image.h"

#ifndef UNFOLD_VERSION
#define UNFOLD_VERSION "unknown"
#endif

namespace unfold::cli {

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
      "              [--embed] [--draco | --no-draco] [--bake]   (glTF output)\n"
      "              [--open-floor]                    (voxel input)\n"
      "              [--repack]                        (OBJ with vt, glTF with UVs)\n"
      "              [--uv-png FILE [--uv-png-color MODE] [--uv-png-size N]]\n"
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
      "                        or FBX, COLLADA .dae, 3DS, 3MF, X, AMF, LWO, Blender and the\n"
      "                        rest of assimp's formats (decoded by the unfold-decode child\n"
      "                        process, written as .glb / .gltf; docs/formats.md)\n"
      "  -o, --output OUTPUT   result: .obj (vt + f v/vt[/vn], other statements kept)\n"
      "                        or .ply (s, t vertex properties), or .glb / .gltf (.bin\n"
      "                        written beside it) with the UVs as TEXCOORD_0; for a glTF\n"
      "                        input .gltf (.bin and images beside it) or .glb, with the new\n"
      "                        UVs in the first free TEXCOORD_n of every triangle primitive\n"
      "                        voxel input: .glb (the surfel mesh with TEXCOORD_0 and, for\n"
      "                        .vox, the voxel colours baked into a PNG texture), .obj, .ply\n"
      "  --open-floor          voxel input: leave out the surfels on the grid's floor (z = 0,\n"
      "                        facing down), which opens an object standing on it into a disc\n"
      "  --repack              keep the UV islands the input has (OBJ vt, glTF TEXCOORD_n)\n"
      "                        and only pack them again into [0,1]^2, each moved rigidly;\n"
      "                        the same as the options key \"mode\": \"repack\"\n"
      "  --uv-png FILE         also write a PNG picture of the result's UV layout: the\n"
      "                        [0,1] square, v up, no antialiasing, seams dark, flipped\n"
      "                        faces hatched red (the bytes of the service's uv.png)\n"
      "  --uv-png-color MODE   chart (default: one flat colour per chart), angle (angle\n"
      "                        error 0..0.5 rad), area (log2 area ratio -2..2), stretch\n"
      "                        (singular value ratio 1..4)\n"
      "  --uv-png-size N       the picture's side in pixels, 16..4096 (default 1024)\n"
      "  --embed               .gltf output: buffer and images as data URIs\n"
      "  --bake                glTF with \"overwrite\": true: textures re-sampled onto the\n"
      "                        new UVs (the options' \"bake\": true)\n"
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
      "   \"overwrite\": true|false,  (glTF only: new UVs become TEXCOORD_0, the old set\n"
      "                             moves to a free slot with the materials updated)\n"
      "   \"bake\": true|false,  (glTF with overwrite: base colour, emissive, occlusion and\n"
      "                        metallic-roughness textures re-sampled onto the new UVs, one\n"
      "                        PNG of packing.resolution texels per mesh and texture)\n"
      "   \"mode\": \"unwrap|repack\", and for repack \"keep_stacked\": true|false (coinciding\n"
      "   islands stay stacked), \"repack_scale\": \"common|texel_density\",\n"
      "   \"source_texcoord\": N (glTF: the TEXCOORD_N to repack)}\n"
      "\n"
      "Exit status: 0 success, 1 output could not be written, 2 bad usage or options,\n"
      "3 unreadable or invalid mesh, 4 the solver failed. A glTF asset that was read\n"
      "and written exits 0; primitives that cannot be parameterized pass through.\n",
      join(preset_names()).c_str());
}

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
    else if (a == "--uv-png")
      slot = &args->uv_png;
    else if (a == "--uv-png-color")
      slot = &args->uv_png_color_text;
    else if (a == "--uv-png-size")
      slot = &args->uv_png_size_text;

    if (slot == nullptr) {
      if (a == "-q" || a == "--quiet" || a == "--embed" || a == "--draco" || a == "--no-draco" ||
          a == "--open-floor" || a == "--repack" || a == "--bake") {
        if (inline_value) return usage_error("option '" + a + "' takes no value");
        if (a == "--open-floor") {
          args->open_floor = true;
        } else if (a == "--repack") {
          args->repack = true;
        } else if (a == "--bake") {
          args->bake = true;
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
  if (args->uv_png && args->uv_png->empty()) return usage_error("--uv-png: empty file name");
  if ((args->uv_png_color_text || args->uv_png_size_text) && !args->uv_png) {
    return usage_error("--uv-png-color and --uv-png-size need --uv-png FILE");
  }
  if (args->uv_png_color_text) {
    if (!uvimage::UvColorFromName(*args->uv_png_color_text)) {
      return usage_error("--uv-png-color: expected one of " + uvimage::UvColorNames() + ", got '" +
                         *args->uv_png_color_text + "'");
    }
    args->uv_png_color = *args->uv_png_color_text;
  }
  if (args->uv_png_size_text) {
    const std::string& t = *args->uv_png_size_text;
    char* end = nullptr;
    const long n = t.empty() ? -1 : std::strtol(t.c_str(), &end, 10);
    if (t.empty() || *end != '\0' || n < uvimage::kMinUvImageSize || n > uvimage::kMaxUvImageSize) {
      return usage_error("--uv-png-size: expected a whole number of pixels from " +
                         std::to_string(uvimage::kMinUvImageSize) + " to " +
                         std::to_string(uvimage::kMaxUvImageSize) + ", got '" + t + "'");
    }
    args->uv_png_size = static_cast<int>(n);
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

}  // namespace unfold::cli
