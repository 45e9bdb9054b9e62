// Unfold service client in C++ with cpp-httplib (built as bin/unfold-client-example).
//
//   unfold-client-example MESH OUTPUT [OPTIONS_JSON]
//
// Submits MESH (multipart parts `mesh`, `options`), polls the job until it is final, writes
// the result to OUTPUT. UNFOLD_URL (default http://127.0.0.1:8080) and UNFOLD_TOKEN configure it.
// Example, from the repository root:
//   build/bin/unfold-client-example tests/data/disk/cat_head.obj cat_head_uv.obj
#include <httplib.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: unfold-client-example MESH OUTPUT [OPTIONS_JSON]\n";
    return 2;
  }
  const std::string mesh_path = argv[1], output = argv[2], options = argc > 3 ? argv[3] : "{}";
  const char* url = std::getenv("UNFOLD_URL");
  httplib::Client client(url != nullptr ? url : "http://127.0.0.1:8080");
  client.set_read_timeout(60);
  if (const char* token = std::getenv("UNFOLD_TOKEN")) client.set_bearer_token_auth(token);

  std::ifstream in(mesh_path, std::ios::binary);
  if (!in) {
    std::cerr << "unfold-client-example: cannot read " << mesh_path << "\n";
    return 1;
  }
  std::ostringstream mesh;
  mesh << in.rdbuf();
  const std::string filename = mesh_path.substr(mesh_path.find_last_of('/') + 1);

  httplib::MultipartFormDataItems parts = {
      {"mesh", mesh.str(), filename, "application/octet-stream"},
      {"options", options, "", "application/json"},
  };
  auto res = client.Post("/v1/jobs", parts);
  if (!res || res->status != 202) {
    std::cerr << "unfold-client-example: submit failed: "
              << (res ? std::to_string(res->status) + " " + res->body
                      : httplib::to_string(res.error()))
              << "\n";
    return 1;
  }
  nlohmann::json job = nlohmann::json::parse(res->body);
  const std::string id = job["id"];
  std::cerr << "unfold-client-example: job " << id << " " << job["status"].get<std::string>()
            << "\n";
  for (;;) {
    const std::string status = job["status"];
    if (status == "succeeded") break;
    if (status == "failed" || status == "canceled") {
      std::cerr << "unfold-client-example: job " << status << ": " << job["error"].dump() << "\n";
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    res = client.Get("/v1/jobs/" + id);
    if (!res || res->status != 200) return 1;
    job = nlohmann::json::parse(res->body);
  }
  res = client.Get("/v1/jobs/" + id + "/result");
  if (!res || res->status != 200) return 1;
  std::ofstream(output, std::ios::binary) << res->body;
  std::cout << job["stats"].dump(2) << "\n";
  return 0;
}
