// glTF scenes: .glb (binary, by its magic) or .gltf JSON with embedded data: URIs.
#include <cstring>

#include "fuzz/fuzz_util.h"
#include "render/gltf_scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const std::string path = glamr::fuzz::WriteTemp(glb ? "x.glb" : "x.gltf", data, size);
  glamr::fuzz::Expect([&] { glamr::render::LoadGltfScene(path); });
  return 0;
}
