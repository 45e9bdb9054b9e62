// The one translation unit that compiles tinygltf (see tinygltf_config.h). Draco is decoded by
// draco_codec.cc, with explicit checks, rather than by tinygltf's own decoder, which indexes
// buffer views unchecked and ignores decode failures.
#define TINYGLTF_IMPLEMENTATION
#include "tinygltf_config.h"
