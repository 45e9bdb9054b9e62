// The one place mesh formats plug into the service: request bytes -> DecodedMesh (the neutral
// PolygonMesh plus what the format's writer needs), and DecodedMesh + UVs -> result bytes.
// Adding a format (glTF/GLB from unfold_gltf) means: a FormatInfo row, a branch in
// decode_request_mesh and one in encode_result. Handlers and workers never name a format.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "unfold/io/mesh_io.h"
#include "unfold/mesh.h"
#include "unfold/status.h"

namespace unfold::service {

struct FormatInfo {
  std::string name;                      // "obj"
  std::vector<std::string> extensions;   // ".obj"
  std::vector<std::string> media_types;  // first one is used for results
  bool input = false;                    // decode_request_mesh reads it
  bool output = false;                   // encode_result writes it
};
// Every format the service knows of, supported or not yet (inputs and outputs flagged).
const std::vector<FormatInfo>& known_formats();

struct MeshUpload {
  std::string bytes;
  std::string filename;      // multipart part filename, or "" for a raw body
  std::string content_type;  // media type without parameters, lower case ("" if none)
  // Further multipart file parts by filename (a .gltf's buffers and images).
  std::map<std::string, std::string> resources;
};

struct DecodedMesh {
  std::string format;                        // known_formats() name of the input
  std::shared_ptr<const io::MeshFile> file;  // OBJ / OFF / PLY source
  const PolygonMesh& mesh() const { return file->mesh; }
};

// kUnsupported (-> 415) when the format is not recognised or not supported, kInvalidMesh
// (-> 422) when the bytes are not a valid file of the recognised format.
StatusOr<DecodedMesh> decode_request_mesh(const MeshUpload& upload);

// The format a result is written in: `requested` ("" = the input's own format when it can hold
// UVs, else obj). kUnsupported for a name that is not an output format.
StatusOr<std::string> result_format(const DecodedMesh& input, const std::string& requested);

struct EncodedAsset {
  std::string format;        // "obj"
  std::string content_type;  // "model/obj"
  std::string bytes;
};
// `uv`: one per mesh vertex. `format` from result_format().
StatusOr<EncodedAsset> encode_result(const DecodedMesh& input, const std::vector<Vec2d>& uv,
                                     const std::string& format);

}  // namespace unfold::service
