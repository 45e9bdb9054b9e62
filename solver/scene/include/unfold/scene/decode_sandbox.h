// Decoding a third-party format out of this process's address space: the bytes go to a child
// process (unfold-decode, which links assimp) over a pipe; it answers with a neutral scene
// message (scene_message.h) that this side validates. The child runs under resource limits it
// applies to itself before it reads a byte (address space, CPU time, open files, no file writes,
// no core dumps), with every inherited descriptor beyond stdin / stdout / stderr closed and, when
// the kernel lets it, in a network namespace of its own; this side enforces a wall-clock timeout
// (kill + reap) and caps what it reads back. Every failure becomes a Status that names the
// format: "the FBX decoder failed: killed by signal 11 (SIGSEGV)".
//
// Spawned with posix_spawn (no fork of a multi-threaded server), no HTTP or threads here.
// What it protects against, and what not: docs/formats.md, "The decoder sandbox".
#pragma once

#include <cstddef>
#include <string>

#include "unfold/scene/scene.h"
#include "unfold/scene/scene_message.h"
#include "unfold/status.h"

namespace unfold::scene {

struct DecoderOptions {
  // The decoder executable; "" = `unfold-decode` beside the running executable
  // (/proc/self/exe's folder).
  std::string decoder_path;
  std::size_t max_address_space = std::size_t{2} << 30;  // the child's RLIMIT_AS, bytes
  int max_cpu_seconds = 60;                              // the child's RLIMIT_CPU
  double timeout_seconds = 60;                           // wall clock, then SIGKILL
  std::size_t max_output_bytes = std::size_t{1} << 30;   // stdout read back, then SIGKILL
  SceneLimits limits;  // applied to the message (its max_message_bytes too)
};

// What happened besides the scene.
struct DecodeReport {
  bool network_isolated = false;  // the child reported its unshare(CLONE_NEWNET) worked
  double seconds = 0;             // wall time of the child
  std::size_t message_bytes = 0;
};

// The decoder's own path for `options` (resolved as described above).
std::string decoder_executable(const DecoderOptions& options);

// Decodes `bytes`, a file in the format `format` (its lower-case extension without the dot,
// "fbx": the importer's hint, and what the messages name, upper-cased). kInvalidMesh for a file
// the decoder refused or could not finish (crash, memory, CPU or wall-time limit, bad message),
// kIoError when the decoder cannot be started.
StatusOr<Scene> decode_in_sandbox(const std::string& bytes, const std::string& format,
                                  const DecoderOptions& options = {},
                                  DecodeReport* report = nullptr);

// Exit codes of unfold-decode, shared by the child and this side's messages.
enum DecoderExit {
  kDecoderOk = 0,
  kDecoderUsage = 2,
  kDecoderImportFailed = 3,  // stderr holds the importer's message
  kDecoderOutOfMemory = 4,
  kDecoderRefused = 5,      // the scene is over SceneLimits or not valid (stderr says why)
  kDecoderSetupFailed = 6,  // a limit could not be applied
};

}  // namespace unfold::scene
