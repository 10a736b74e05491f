// `sparksim export-scene`: the world, cars and camera of one frame as glTF, for Blender.
#include <cctype>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "frame_args.h"
#include "sparksim/core/error.h"
#include "sparksim/render/scene_export.h"

namespace sparksim {
namespace {

struct ExportSceneArgs {
  FrameArgs frame;
  std::string out;
};

void RunExportScene(const ExportSceneArgs& a) {
  namespace fs = std::filesystem;
  std::string ext = fs::path(a.out).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  CheckInput(ext == ".glb" || ext == ".gltf", "", 0, "--out", "must end in .glb or .gltf");

  FrameSelection selection(a.frame);
  const FrameSelection::Frame frame = selection.Place(selection.frames().front());
  SceneExportOptions options;
  options.seed = a.frame.seed;
  options.ego_on_track = EgoOnTrack{frame.plan.ego.s, frame.plan.ego.d, frame.plan.ego.yaw};
  const fs::path parent = fs::path(a.out).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  ExportSceneGltf(*frame.stage, selection.source().camera(), frame.placed.world_from_cam,
                  frame.placed.cars, a.out, options);
  std::cerr << "exported " << frame.stage->scene().name << " ("
            << frame.stage->geometry().mesh.triangles.size() << " track triangles), "
            << frame.placed.cars.size() << " cars and the camera -> " << a.out << "\n";
}

}  // namespace

void RegisterExportSceneCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<ExportSceneArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export-scene",
      "Write one frame's track, cars, camera and sun as glTF (.glb or .gltf) for Blender");
  AddFrameOptions(*cmd, a->frame, /*multiple_frames=*/false);
  cmd->add_option("--out", a->out, "Output file (.glb or .gltf)")->required();
  cmd->callback([a, &exit_code] {
    RunExportScene(*a);
    exit_code = 0;
  });
}

}  // namespace sparksim
