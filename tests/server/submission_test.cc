// parse_submission (server/src/routes/submission.h): the mesh's bytes reach the decoder without a
// copy. The upload's buffer must be the very buffer httplib read the body into (raw body) or the
// "mesh" part into (multipart): a copy anywhere on the way (into the upload, or per stage) gives
// a different address, and a 1M-face OBJ of 42 MB would be held twice while it is decoded.
#include "routes/submission.h"

#include <gtest/gtest.h>

#include <string>

namespace unfold::service {
namespace {

// A triangulated n x n grid of the unit square as OBJ text (2 n^2 faces).
std::string grid_obj(int n) {
  std::string obj;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      obj += "v " + std::to_string(double(i) / n) + " " + std::to_string(double(j) / n) + " 0\n";
  auto id = [n](int i, int j) { return std::to_string(j * (n + 1) + i + 1); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      obj += "f " + id(i, j) + " " + id(i + 1, j) + " " + id(i + 1, j + 1) + "\n";
      obj += "f " + id(i, j) + " " + id(i + 1, j + 1) + " " + id(i, j + 1) + "\n";
    }
  return obj;
}

TEST(Submission, RawBodyIsMovedIntoTheUploadNotCopied) {
  ServerConfig config;
  DecodeSlots slots(1);
  httplib::Request req;
  req.method = "POST";
  req.headers.emplace("Content-Type", "model/obj");
  req.body = grid_obj(20);
  const std::size_t size = req.body.size();
  const char* buffer = req.body.data();
  JobInput input;
  std::string format;
  MeshUpload upload;
  const std::optional<Problem> problem =
      parse_submission(config, slots, req, &input, &format, &upload);
  ASSERT_FALSE(problem) << problem->detail;
  EXPECT_EQ(input.mesh.faces, 800u);
  EXPECT_EQ(input.upload_bytes, size);
  EXPECT_EQ(upload.bytes.size(), size);
  EXPECT_EQ(static_cast<const void*>(upload.bytes.data()), static_cast<const void*>(buffer))
      << "the body was copied on its way to the decoder";
  EXPECT_TRUE(req.body.empty());
}

TEST(Submission, MultipartMeshPartIsMovedIntoTheUploadNotCopied) {
  ServerConfig config;
  DecodeSlots slots(1);
  httplib::Request req;
  req.method = "POST";
  req.headers.emplace("Content-Type", "multipart/form-data; boundary=xyz");
  req.files.emplace("mesh", httplib::MultipartFormData{"mesh", grid_obj(20), "grid.obj", ""});
  req.files.emplace("options",
                    httplib::MultipartFormData{"options", R"({"preset": "lscm"})", "", ""});
  const std::string& content = req.files.find("mesh")->second.content;
  const std::size_t size = content.size();
  const char* buffer = content.data();
  JobInput input;
  std::string format;
  MeshUpload upload;
  const std::optional<Problem> problem =
      parse_submission(config, slots, req, &input, &format, &upload);
  ASSERT_FALSE(problem) << problem->detail;
  EXPECT_EQ(input.mesh.faces, 800u);
  EXPECT_EQ(input.options.preset, "lscm");
  EXPECT_EQ(upload.bytes.size(), size);
  EXPECT_EQ(upload.filename, "grid.obj");
  EXPECT_EQ(static_cast<const void*>(upload.bytes.data()), static_cast<const void*>(buffer))
      << "the mesh part was copied on its way to the decoder";
}

// A refused request still names its defect (the move does not lose the body before the checks).
TEST(Submission, EmptyRawBodyIsStillRefused) {
  ServerConfig config;
  DecodeSlots slots(1);
  httplib::Request req;
  req.method = "POST";
  req.headers.emplace("Content-Type", "model/obj");
  JobInput input;
  std::string format;
  MeshUpload upload;
  const std::optional<Problem> problem =
      parse_submission(config, slots, req, &input, &format, &upload);
  ASSERT_TRUE(problem);
  EXPECT_EQ(problem->status, 400);
}

}  // namespace
}  // namespace unfold::service
