// Reading a glTF/GLB file back with tinygltf directly, to check what a writer put in it.
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <tiny_gltf.h>  // configured by sparksim_asset (sim/asset/CMakeLists.txt)

namespace sparksim::testing {

inline tinygltf::Model ReadGltfModel(const std::string& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error;
  std::string warning;
  const bool binary = std::filesystem::path(path).extension() == ".glb";
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &error, &warning, path)
                         : loader.LoadASCIIFromFile(&model, &error, &warning, path);
  EXPECT_TRUE(ok) << path << ": " << error << " " << warning;
  return model;
}

}  // namespace sparksim::testing
