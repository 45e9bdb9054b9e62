// cgal_parameterize: the CGAL baseline for bench/run_bench.sh.
//
//   cgal_parameterize MESH [--method lscm|arap] [--reps N] [--min-time-ms T] [--arap-iterations N]
//                          [--arap-lambda X] [--uv-out FILE.obj] [--tune-allocator]
//
// Reads an OBJ / OFF / PLY disc with CGAL::IO::read_polygon_mesh into a Surface_mesh, runs
// CGAL::Surface_mesh_parameterization (LSCM_parameterizer_3 or ARAP_parameterizer_3, both with
// their default Two_vertices_parameterizer_3 border and default Eigen solvers), times only the
// parameterize() call with std::chrono::steady_clock (best of N calls; with --min-time-ms, more
// calls until they took T ms together, at most 200), and prints one JSON line:
//   {"method":"cgal_lscm","mesh":...,"status":"ok","time_ms":...,"time_ms_runs":[...],
//    "reps":N,"faces":...,"vertices":...,<every unfold::Metrics field>}
// On failure: {"method":...,"mesh":...,"status":"error","error":"..."} and exit status 1.
// --tune-allocator: glibc malloc as unfold-server sets it (unfold/platform/allocator.h), the
// flag unfold_parameterize also takes, so both sides can run under the same allocator.
//
// The metrics use unfold::compute_metrics on a PolygonMesh taken from the Surface_mesh as read
// (vertex indices in file order, which Surface_mesh keeps for OBJ / OFF / PLY; faces as in the
// file). Polygonal inputs are triangulated (on a copy) for CGAL only; the metrics still see the
// original faces, so they follow unfold's split rule.
//
// All CGAL headers stay in this file: it is slow to compile.
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_parameterization/ARAP_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Error_code.h>
#include <CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>
#include <CGAL/boost/graph/IO/polygon_mesh_io.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/metrics.h"
#include "unfold/platform/allocator.h"

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point2 = Kernel::Point_2;
using Point3 = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point3>;
using VertexDescriptor = boost::graph_traits<SurfaceMesh>::vertex_descriptor;
using HalfedgeDescriptor = boost::graph_traits<SurfaceMesh>::halfedge_descriptor;
using UvMap = SurfaceMesh::Property_map<VertexDescriptor, Point2>;
namespace SMP = CGAL::Surface_mesh_parameterization;
namespace PMP = CGAL::Polygon_mesh_processing;

// --min-time-ms adds calls up to this many in all.
constexpr int kMaxCalls = 200;

struct Args {
  std::string mesh;
  std::string method = "lscm";
  int reps = 3;
  double min_time_ms = 0;
  int arap_iterations = 50;
  double arap_lambda = 1000;
  std::string uv_out;
  bool tune_allocator = false;
};

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// JSON has no inf / nan: print them as null.
std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  std::ostringstream os;
  os << std::setprecision(10) << x;
  return os.str();
}

[[noreturn]] void fail(const Args& a, const std::string& message) {
  std::printf("{\"method\":%s,\"mesh\":%s,\"status\":\"error\",\"error\":%s}\n",
              json_string("cgal_" + a.method).c_str(), json_string(a.mesh).c_str(),
              json_string(message).c_str());
  std::exit(1);
}

void usage() {
  std::fprintf(
      stderr,
      "usage: cgal_parameterize MESH [--method lscm|arap] [--reps N] [--min-time-ms T]\n"
      "                         [--arap-iterations N] [--arap-lambda X] [--uv-out F.obj]\n"
      "                         [--tune-allocator]\n");
}

bool parse_args(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "cgal_parameterize: %s needs a value\n", name);
        return nullptr;
      }
      return argv[++i];
    };
    if (s == "--method") {
      const char* v = value("--method");
      if (!v) return false;
      a->method = v;
    } else if (s == "--reps") {
      const char* v = value("--reps");
      if (!v) return false;
      a->reps = std::atoi(v);
    } else if (s == "--min-time-ms") {
      const char* v = value("--min-time-ms");
      if (!v) return false;
      a->min_time_ms = std::atof(v);
    } else if (s == "--arap-iterations") {
      const char* v = value("--arap-iterations");
      if (!v) return false;
      a->arap_iterations = std::atoi(v);
    } else if (s == "--arap-lambda") {
      const char* v = value("--arap-lambda");
      if (!v) return false;
      a->arap_lambda = std::atof(v);
    } else if (s == "--uv-out") {
      const char* v = value("--uv-out");
      if (!v) return false;
      a->uv_out = v;
    } else if (s == "--tune-allocator") {
      a->tune_allocator = true;
    } else if (s == "-h" || s == "--help") {
      return false;
    } else if (!s.empty() && s[0] == '-') {
      std::fprintf(stderr, "cgal_parameterize: unknown option %s\n", s.c_str());
      return false;
    } else if (a->mesh.empty()) {
      a->mesh = s;
    } else {
      std::fprintf(stderr, "cgal_parameterize: more than one mesh given\n");
      return false;
    }
  }
  if (a->mesh.empty()) return false;
  if (a->method != "lscm" && a->method != "arap") {
    std::fprintf(stderr, "cgal_parameterize: --method must be lscm or arap\n");
    return false;
  }
  if (a->reps < 1) a->reps = 1;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!parse_args(argc, argv, &args)) {
    usage();
    return 2;
  }
  if (args.tune_allocator && !unfold::platform::configure_allocator().applied)
    fail(args, "--tune-allocator: malloc not tunable here");

  SurfaceMesh read;
  if (!CGAL::IO::read_polygon_mesh(args.mesh, read) || read.number_of_faces() == 0) {
    fail(args, "CGAL::IO::read_polygon_mesh could not read a polygon mesh");
  }
  if (read.has_garbage()) read.collect_garbage();

  // The metrics mesh: Surface_mesh vertex index = file order.
  unfold::PolygonMesh poly;
  poly.positions.reserve(read.number_of_vertices());
  for (VertexDescriptor v : read.vertices()) {
    if (static_cast<std::size_t>(v.idx()) != poly.positions.size())
      fail(args, "vertex indices not contiguous");
    const Point3& p = read.point(v);
    poly.positions.push_back({p.x(), p.y(), p.z()});
  }
  bool all_triangles = true;
  for (auto f : read.faces()) {
    std::vector<int> face;
    for (VertexDescriptor v : CGAL::vertices_around_face(read.halfedge(f), read)) {
      face.push_back(static_cast<int>(v.idx()));
    }
    if (face.size() != 3) all_triangles = false;
    poly.add_face(face);
  }

  SurfaceMesh tri = read;  // what CGAL parameterizes (vertex indices unchanged)
  if (!all_triangles && !PMP::triangulate_faces(tri)) fail(args, "could not triangulate faces");

  const HalfedgeDescriptor border = PMP::longest_border(tri).first;
  if (border == SurfaceMesh::null_halfedge()) fail(args, "mesh has no boundary (not a disc)");

  UvMap uvmap = tri.add_property_map<VertexDescriptor, Point2>("v:uv", Point2(0, 0)).first;
  std::vector<double> runs;
  double spent_ms = 0;
  for (int r = 0; r < args.reps || (spent_ms < args.min_time_ms && r < kMaxCalls); ++r) {
    SMP::Error_code err = SMP::OK;
    std::chrono::steady_clock::time_point t0, t1;
    if (args.method == "lscm") {
      using Parameterizer = SMP::LSCM_parameterizer_3<SurfaceMesh>;
      Parameterizer parameterizer;
      t0 = std::chrono::steady_clock::now();
      err = SMP::parameterize(tri, parameterizer, border, uvmap);
      t1 = std::chrono::steady_clock::now();
    } else {
      using Parameterizer = SMP::ARAP_parameterizer_3<SurfaceMesh>;
      Parameterizer parameterizer(Parameterizer::Border_parameterizer(),
                                  Parameterizer::Solver_traits(), args.arap_lambda,
                                  static_cast<unsigned int>(std::max(1, args.arap_iterations)));
      t0 = std::chrono::steady_clock::now();
      err = SMP::parameterize(tri, parameterizer, border, uvmap);
      t1 = std::chrono::steady_clock::now();
    }
    if (err != SMP::OK) fail(args, std::string("CGAL: ") + SMP::get_error_message(err));
    runs.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    spent_ms += runs.back();
  }

  std::vector<unfold::Vec2d> uv(poly.positions.size(), unfold::Vec2d{0, 0});
  for (VertexDescriptor v : tri.vertices()) {
    const Point2& p = uvmap[v];
    uv[v.idx()] = {p.x(), p.y()};
  }
  const unfold::Metrics m = unfold::compute_metrics(poly, uv);

  if (!args.uv_out.empty()) {
    std::ofstream os(args.uv_out);
    os << std::setprecision(17);
    for (std::size_t i = 0; i < poly.positions.size(); ++i) {
      os << "v " << poly.positions[i][0] << ' ' << poly.positions[i][1] << ' '
         << poly.positions[i][2] << "\nvt " << uv[i][0] << ' ' << uv[i][1] << '\n';
    }
    for (std::size_t f = 0; f < poly.num_faces(); ++f) {
      os << 'f';
      for (int k = 0; k < poly.face_size(f); ++k) {
        const int i = poly.face_begin(f)[k] + 1;
        os << ' ' << i << '/' << i;
      }
      os << '\n';
    }
    if (!os) fail(args, "could not write " + args.uv_out);
  }

  std::ostringstream js;
  js << "{\"method\":" << json_string("cgal_" + args.method)
     << ",\"mesh\":" << json_string(args.mesh) << ",\"status\":\"ok\",\"time_ms\":"
     << json_number(*std::min_element(runs.begin(), runs.end())) << ",\"time_ms_runs\":[";
  for (std::size_t i = 0; i < runs.size(); ++i) js << (i ? "," : "") << json_number(runs[i]);
  js << "],\"reps\":" << runs.size() << ",\"faces\":" << m.faces << ",\"vertices\":" << m.vertices
     << ",\"angle_error_mean_rad\":" << json_number(m.angle_error_mean_rad)
     << ",\"angle_error_max_rad\":" << json_number(m.angle_error_max_rad)
     << ",\"area_ratio_mean\":" << json_number(m.area_ratio_mean)
     << ",\"length_ratio_mean\":" << json_number(m.length_ratio_mean)
     << ",\"stretch_l2\":" << json_number(m.stretch_l2)
     << ",\"stretch_linf\":" << json_number(m.stretch_linf)
     << ",\"qc_mean\":" << json_number(m.qc_mean) << ",\"qc_p95\":" << json_number(m.qc_p95)
     << ",\"flipped_faces\":" << m.flipped_faces << ",\"overlapping_faces\":" << m.overlapping_faces
     << "}";
  std::printf("%s\n", js.str().c_str());
  return 0;
}
