# sparksim_asset: the car asset (mesh, parts, materials, keypoints): glTF through tinygltf,
# every other mesh format through assimp with a keypoints.yaml sidecar, and the glTF writer.
add_library(sparksim_asset
  src/asset.cc
  src/asset_assimp.cc
  src/asset_gltf.cc
  src/gltf_util.cc
  src/wheels.cc
)
target_include_directories(sparksim_asset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# tinygltf decodes no images here: textures are not part of the car asset, and every image
# file of the project goes through OpenImageIO. Public: every file that includes tiny_gltf.h
# must see the same configuration.
target_compile_definitions(sparksim_asset PUBLIC TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
                                                 TINYGLTF_NO_EXTERNAL_IMAGE)
target_link_libraries(sparksim_asset PUBLIC sparksim_core sparksim_geometry PRIVATE assimp::assimp)
