// embed_assets: the web page's files (issue 19, docs/web.md) as C++ source, run at build time by
// server/CMakeLists.txt. Plain C++ and zlib (a host tool: no Eigen, no httplib).
//
//   embed_assets OUT.cc MANIFEST
//
// MANIFEST: one asset a line, four tab-separated fields: URL path, Content-Type, mode, source
// file. Mode `copy` embeds the file as it is; `three-addon` (three's examples/jsm files) first
// rewrites the bare module specifier 'three' to '/ui/three/three.module.js' and three's Draco
// decoder folder (../libs/draco/gltf/ and ../libs/draco/) to '/ui/three/draco/', then checks that
// every import and export specifier left resolves to an asset of the manifest (else exit 1:
// a three update that imports something new fails the build, not the page).
//
// OUT.cc defines web_assets() (web_assets.h): for each asset its path, Content-Type, identity
// bytes, gzip bytes (only when smaller, else empty) and a strong ETag (the first 128 bits of the
// SHA-256 of the identity bytes, quoted).
#include <zlib.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Asset {
  std::string path, content_type, mode, source;
  std::string identity, gzip, etag;
};

[[noreturn]] void die(const std::string& message) {
  std::cerr << "embed_assets: " << message << "\n";
  std::exit(1);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) die("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// SHA-256 (FIPS 180-4).
std::array<std::uint8_t, 32> sha256(const std::string& data) {
  static const std::uint32_t k[64] = {
      0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
      0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
      0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
      0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
      0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
      0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
      0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
      0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
      0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
      0xc67178f2};
  std::uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                        0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::string m = data;
  const std::uint64_t bits = static_cast<std::uint64_t>(data.size()) * 8;
  m.push_back(static_cast<char>(0x80));
  while (m.size() % 64 != 56) m.push_back('\0');
  for (int i = 7; i >= 0; --i) m.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
  auto rotr = [](std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); };
  for (std::size_t off = 0; off < m.size(); off += 64) {
    std::uint32_t w[64];
    for (int i = 0; i < 16; ++i) {
      w[i] = 0;
      for (int j = 0; j < 4; ++j) {
        w[i] = (w[i] << 8) | static_cast<std::uint8_t>(m[off + 4 * i + j]);
      }
    }
    for (int i = 16; i < 64; ++i) {
      const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; ++i) {
      const std::uint32_t t1 =
          hh + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + k[i] + w[i];
      const std::uint32_t t2 =
          (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
      hh = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
    h[4] += e;
    h[5] += f;
    h[6] += g;
    h[7] += hh;
  }
  std::array<std::uint8_t, 32> out{};
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 4; ++j) out[4 * i + j] = static_cast<std::uint8_t>(h[i] >> (24 - 8 * j));
  }
  return out;
}

std::string etag_of(const std::string& bytes) {
  const auto digest = sha256(bytes);
  std::string tag = "\"";
  char hex[3];
  for (int i = 0; i < 16; ++i) {
    std::snprintf(hex, sizeof hex, "%02x", digest[i]);
    tag += hex;
  }
  return tag + "\"";
}

// gzip (RFC 1952) at the best compression; the header's time is 0, so the bytes depend on the
// input alone.
std::string gzip(const std::string& data) {
  z_stream z{};
  if (deflateInit2(&z, Z_BEST_COMPRESSION, Z_DEFLATED, 15 + 16, 9, Z_DEFAULT_STRATEGY) != Z_OK) {
    die("deflateInit2 failed");
  }
  std::string out(deflateBound(&z, data.size()) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(&out[0]);
  z.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) die("deflate failed");
  return out;
}

std::string replace_all(std::string text, const std::string& from, const std::string& to,
                        int* count) {
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
    ++*count;
  }
  return text;
}

// The module specifiers of the static imports and re-exports: `import ... from 'x'`,
// `} from 'x'` (the last line of a multi-line import), `export ... from 'x'`, `import 'x'`, each
// at the start of a line (so the examples in three's doc comments, ` * @three_import ...`, are
// not read), and any `import('x')`.
std::vector<std::string> specifiers(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream lines(text);
  std::string line;
  auto quoted_after = [&](std::size_t at) {
    while (at < line.size() && (line[at] == ' ' || line[at] == '\t' || line[at] == '(')) ++at;
    if (at >= line.size() || (line[at] != '\'' && line[at] != '"')) return;
    const std::size_t end = line.find(line[at], at + 1);
    if (end != std::string::npos) out.push_back(line.substr(at + 1, end - at - 1));
  };
  while (std::getline(lines, line)) {
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    const std::string head = line.substr(first);
    const bool statement = head.rfind("import", 0) == 0 || head.rfind("export", 0) == 0 ||
                           head.rfind("}", 0) == 0;
    if (statement) {
      const std::size_t from = line.find(" from ", first);
      if (from != std::string::npos) {
        quoted_after(from + 6);
      } else if (head.rfind("import", 0) == 0) {
        quoted_after(first + 6);
      }
    }
    for (std::size_t at = line.find("import("); at != std::string::npos;
         at = line.find("import(", at + 7)) {
      if (line.compare(first, 2, "//") == 0 || line.compare(first, 1, "*") == 0) break;
      quoted_after(at + 6);
    }
  }
  return out;
}

// `spec` resolved against the URL path `base` (a file), as a browser resolves a relative URL;
// "" for a bare specifier.
std::string resolve(const std::string& base, const std::string& spec) {
  if (!spec.empty() && spec[0] == '/') return spec;
  if (spec.rfind("./", 0) != 0 && spec.rfind("../", 0) != 0) return "";
  std::vector<std::string> parts;
  std::string seg;
  std::istringstream b(base.substr(0, base.rfind('/')));
  while (std::getline(b, seg, '/')) {
    if (!seg.empty()) parts.push_back(seg);
  }
  std::istringstream s(spec);
  while (std::getline(s, seg, '/')) {
    if (seg == ".." && !parts.empty()) {
      parts.pop_back();
    } else if (seg != "." && seg != ".." && !seg.empty()) {
      parts.push_back(seg);
    }
  }
  std::string out;
  for (const auto& p : parts) out += "/" + p;
  return out;
}

// A C++ string literal of `bytes`, split over lines: printable ASCII as it is, everything else
// (and the characters a literal treats specially) as three-digit octal escapes, which never
// run into the character after them.
void write_literal(std::ostream& out, const std::string& bytes) {
  std::size_t column = 0;
  out << "\n    \"";
  for (unsigned char c : bytes) {
    if (column >= 100) {
      out << "\"\n    \"";
      column = 0;
    }
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\' && c != '?') {
      out << static_cast<char>(c);
      ++column;
    } else {
      char esc[5];
      std::snprintf(esc, sizeof esc, "\\%03o", c);
      out << esc;
      column += 4;
    }
  }
  out << "\"";
}

// A short string (a path, a type, an ETag) as one literal.
std::string cxx_string(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) die("usage: embed_assets OUT.cc MANIFEST");
  const std::string out_path = argv[1];
  std::vector<Asset> assets;
  {
    std::istringstream manifest(read_file(argv[2]));
    std::string line;
    while (std::getline(manifest, line)) {
      if (line.empty()) continue;
      std::vector<std::string> fields;
      std::istringstream f(line);
      std::string field;
      while (std::getline(f, field, '\t')) fields.push_back(field);
      if (fields.size() != 4) die("manifest line without 4 fields: " + line);
      assets.push_back({fields[0], fields[1], fields[2], fields[3], "", "", ""});
    }
  }
  std::set<std::string> paths;
  for (const Asset& a : assets) {
    if (!paths.insert(a.path).second) die("two assets at " + a.path);
  }

  for (Asset& a : assets) {
    a.identity = read_file(a.source);
    if (a.mode == "three-addon") {
      int n = 0;
      a.identity = replace_all(a.identity, "from 'three'", "from '/ui/three/three.module.js'", &n);
      a.identity = replace_all(a.identity, "from \"three\"", "from \"/ui/three/three.module.js\"", &n);
      a.identity = replace_all(a.identity, "'../libs/draco/gltf/", "'/ui/three/draco/", &n);
      a.identity = replace_all(a.identity, "'../libs/draco/", "'/ui/three/draco/", &n);
      for (const std::string& spec : specifiers(a.identity)) {
        const std::string target = resolve(a.path, spec);
        if (target.empty()) die(a.source + ": bare module specifier '" + spec + "' left");
        if (paths.count(target) == 0) {
          die(a.source + ": imports '" + spec + "' (" + target + "), which is not embedded");
        }
      }
    } else if (a.mode != "copy") {
      die("unknown mode '" + a.mode + "' for " + a.path);
    }
    a.etag = etag_of(a.identity);
    std::string z = gzip(a.identity);
    if (z.size() < a.identity.size()) a.gzip = std::move(z);
  }

  std::ostringstream cc;
  cc << "// Generated by server/tools/embed_assets.cc at build time: do not edit.\n"
        "#include \"web_assets.h\"\n\nnamespace unfold::service {\nnamespace {\n\n";
  for (std::size_t i = 0; i < assets.size(); ++i) {
    const Asset& a = assets[i];
    cc << "// " << a.path << " (" << a.identity.size() << " bytes, gzip " << a.gzip.size()
       << ")\nconst char kIdentity" << i << "[] =";
    write_literal(cc, a.identity);
    cc << ";\nconst char kGzip" << i << "[] =";
    write_literal(cc, a.gzip);
    cc << ";\n\n";
  }
  cc << "}  // namespace\n\nconst std::vector<WebAsset>& web_assets() {\n"
        "  static const std::vector<WebAsset> assets = {\n";
  for (std::size_t i = 0; i < assets.size(); ++i) {
    const Asset& a = assets[i];
    cc << "      {" << cxx_string(a.path) << ", " << cxx_string(a.content_type) << ",\n"
       << "       {kIdentity" << i << ", sizeof kIdentity" << i << " - 1},\n"
       << "       {kGzip" << i << ", sizeof kGzip" << i << " - 1},\n"
       << "       " << cxx_string(a.etag) << "},\n";
  }
  cc << "  };\n  return assets;\n}\n\n}  // namespace unfold::service\n";

  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  out << cc.str();
  if (!out) die("cannot write " + out_path);
  return 0;
}
