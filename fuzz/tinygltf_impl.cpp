// The tinygltf implementation, compiled into the glTF fuzz target with the fuzzer's coverage
// instrumentation (see CMakeLists.txt). The loader installs its own image callback, so the stb
// image reader and writer are left out.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>
