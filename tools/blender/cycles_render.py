#!/usr/bin/env python3
"""Render a frame exported by `sparksim export-scene` with Blender Cycles (CPU).

A developer's tool, not part of the test suite: it times Cycles on the same frame as
sparksim's own renderer and makes a picture to put beside sparksim's (docs/shading.md,
"Beside Blender Cycles"). Run it through `./run cycles-render ...`, which makes the pinned
Blender environment (.venv-blender, tools/blender/requirements.txt: bpy from PyPI), or with
any Python that has `bpy` 4.x:

    sparksim export-scene --scene scenes/yas_marina_straight.yaml --ego s=100 \\
        --car s=115.6,d=1.5 --out /tmp/frame.glb
    ./run cycles-render --scene /tmp/frame.glb --out /tmp/cycles.png --json /tmp/cycles.json

What is set up to match sparksim's `pbr` shading model (docs/shading.md, "In the renderer"):

- the exported camera (its pose, and the image size and field of view of the intrinsics in
  the camera node's extras; ideal pinhole: no lens distortion);
- the exported sun, a directional light of strength pi * intensity (the `pbr` model's
  irradiance E_sun = pi * sun_radiance, Lighting in sparksim/render/renderer.h), the sun's
  colour, and the scene's angular diameter (default 0.53 deg);
- the world: sparksim's gradient sky (horizon to zenith by the square root of the
  elevation's sine, the glow around the sun, the ground's colour / 2 below the horizon), from
  the scene YAML's `sky` (`--scene-yaml`, or scenes/<name>.yaml of the repository when the
  frame's scene name has one), and the distance haze towards the horizon colour on what the
  camera sees (`--no-haze` leaves it out);
- materials: the importer's Principled BSDF from glTF metallic-roughness; the track's
  materials get their role's specular level (sim/scene/src/track_geometry.cc, FinishOf), the
  paint (`livery_*`) a clear coat of weight 1 and roughness 0.05;
- the film: the 'Standard' view transform (the sRGB curve, no tone curve), an exposure of
  log2(ACES(0.6 * 0.18) / 0.18) = -0.361 stops, so that mid-grey lands where sparksim's
  default exposure 0.6 and ACES curve put it; no dithering. `--tone aces` instead applies
  sparksim's own film (ACES(0.6 L), sRGB codes) to Cycles' linear image, so that the two
  images differ by their light alone.

Cycles: CPU, `--samples` per pixel (16; adaptive sampling off unless --adaptive-threshold, the
denoiser off), total light
bounces `--bounces` (1: the path ends at the second surface, so a pixel gets the sun and the
sky as direct light with shadows and no light between surfaces, as sparksim shades it; more
bounces add global illumination), `--threads` (0: all cores). The world's importance map is
256 x 128 (the sky is smooth; Cycles' automatic 1024 x 512 costs ~3 s of set-up here).
"""

import argparse
import json
import math
import os
import platform
import resource
import struct
import sys
import time

try:
    import bpy
except ImportError:  # pragma: no cover
    sys.exit("cycles_render.py: needs Blender's Python module bpy (./run cycles-render makes "
             "a virtual environment with it)")

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# sparksim's film (RenderOptions::exposure) and its ACES curve (sparksim/sensor/tone.h).
SPARKSIM_EXPOSURE = 0.6


def aces(x):
    x = max(x, 0.0)
    return min(max((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0), 1.0)


# Blender's exposure (stops) under 'Standard' that puts scene-linear mid-grey (0.18) where
# sparksim's default film does: 0.18 * 2^E = ACES(0.6 * 0.18).
MID_GREY = 0.18
DEFAULT_EXPOSURE_STOPS = math.log2(aces(SPARKSIM_EXPOSURE * MID_GREY) / MID_GREY)

# The scene file's named colours (ParseColor in sim/scene/src/track.cc).
NAMED_COLOURS = {
    "white": "#f0f0f0", "black": "#101010", "red": "#c8161e", "blue": "#1f4fb4",
    "yellow": "#f2c40c", "green": "#2f8f3a", "orange": "#f07820", "grey": "#808080",
    "light_grey": "#b8b8b8", "dark_grey": "#484848", "asphalt": "#505052",
    "concrete": "#b9b5ab", "grass": "#4f7a2c", "dry_grass": "#a09a62", "sand": "#d4bc8e",
    "gravel": "#c4b18a", "steel": "#a7adb2", "teal": "#2b7a86",
}

# The specular level (F0 = 0.08 * specular) of each track material role (FinishOf in
# sim/scene/src/track_geometry.cc); a material's name is "<role>_<rrggbb>". Blender's
# Principled BSDF has the same parametrisation: F0 = 0.08 * "Specular IOR Level" at IOR 1.5.
ROLE_SPECULAR = {
    "asphalt": 0.35, "edge_line": 0.5, "kerb": 0.5, "runoff_grass": 0.2,
    "runoff_asphalt": 0.35, "runoff_painted_asphalt": 0.45, "runoff_gravel": 0.2,
    "ground": 0.2, "wall": 0.3, "tecpro": 0.5, "armco": 1.0, "fence": 0.6,
    "grandstand": 0.4, "roof": 0.5, "structure": 0.5, "gantry": 0.5, "pole": 0.8,
    "lamp": 0.5,
}

# The scene file's defaults (sim/scene/include/sparksim/scene/track.h).
DEFAULT_SKY = {"zenith_color": "#3d6fb6", "horizon_color": "#bcd3e6", "intensity": 1.0,
               "haze_density": 0.0004, "model": "gradient"}
DEFAULT_SUN_DIAMETER_DEG = 0.53


def parse_colour(value):
    """A scene-file colour (a name or "#rrggbb", sRGB) as linear RGB."""
    hexcode = NAMED_COLOURS.get(value, value)
    if not (isinstance(hexcode, str) and len(hexcode) == 7 and hexcode[0] == "#"):
        raise ValueError(f"unknown colour {value!r}")
    out = []
    for c in range(3):
        s = int(hexcode[1 + 2 * c:3 + 2 * c], 16) / 255.0
        out.append(s / 12.92 if s <= 0.04045 else ((s + 0.055) / 1.055) ** 2.4)
    return out


def read_glb_json(path):
    """The glTF JSON of a .glb or .gltf file (the exporter's extras, its light)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] == b"glTF":
        length, kind = struct.unpack("<II", data[12:20])
        if kind != 0x4E4F534A:  # "JSON"
            raise ValueError(f"{path}: the first chunk of the .glb is not JSON")
        return json.loads(data[20:20 + length])
    return json.loads(data)


def find_scene_yaml(args, gltf):
    """The scene YAML to read the sky from: --scene-yaml, else scenes/<name>.yaml."""
    if args.scene_yaml:
        return args.scene_yaml
    name = gltf.get("extras", {}).get("scene")
    if name:
        for root in (os.getcwd(), REPO):
            candidate = os.path.join(root, "scenes", name + ".yaml")
            if os.path.isfile(candidate):
                print(f"cycles_render: sky from {candidate} (the frame's scene '{name}'; "
                      "--scene-yaml to give another)", file=sys.stderr)
                return candidate
    print("cycles_render: no scene YAML (--scene-yaml): the sky is the scene file's default",
          file=sys.stderr)
    return None


def read_sky(path):
    """The sky and the sun's angular diameter from a scene YAML (defaults where absent)."""
    sky = dict(DEFAULT_SKY)
    diameter = DEFAULT_SUN_DIAMETER_DEG
    if path:
        import yaml  # PyYAML, in tools/blender/requirements.txt
        with open(path, encoding="utf-8") as f:
            scene = yaml.safe_load(f) or {}
        sky.update(scene.get("sky") or {})
        diameter = (scene.get("sun") or {}).get("angular_diameter_deg", diameter)
    if sky.get("model", "gradient") != "gradient":
        print(f"cycles_render: sky.model {sky['model']} is not reproduced; the world is the "
              "gradient of zenith_color and horizon_color", file=sys.stderr)
    intensity = float(sky["intensity"])
    return {
        "zenith": [c * intensity for c in parse_colour(sky["zenith_color"])],
        "horizon": [c * intensity for c in parse_colour(sky["horizon_color"])],
        "haze_per_m": float(sky["haze_density"]),
        "sun_diameter_rad": math.radians(float(diameter)),
        "source": path,
    }


def math_node(nodes, links, op, a, b=None, value=None):
    """A Math node a OP b: a a socket or a constant, b a socket or, as value, a constant."""
    n = nodes.new("ShaderNodeMath")
    n.operation = op
    if isinstance(a, (int, float)):
        n.inputs[0].default_value = a
    else:
        links.new(a, n.inputs[0])
    if b is not None:
        links.new(b, n.inputs[1])
    elif value is not None:
        n.inputs[1].default_value = value
    return n.outputs[0]


def colour_mix(nodes, links, factor):
    """A Mix node in colour mode: (node, input A, input B, output)."""
    n = nodes.new("ShaderNodeMix")
    n.data_type = "RGBA"
    links.new(factor, n.inputs[0])
    a, b = (s for s in n.inputs if s.type == "RGBA")
    out = next(s for s in n.outputs if s.type == "RGBA")
    return a, b, out


def build_world(scene, sky, to_sun, sun_radiance, ground):
    """sparksim's gradient sky (SkyLight::Background, sim/render/src/sky_light.cc) as the
    world: above the horizon horizon (1 - w) + zenith w, w = sqrt(z), plus the sun's glow
    0.08 sun_radiance max(d . to_sun, 0)^32; below it the ground's colour / 2."""
    world = bpy.data.worlds.new("sparksim_sky")
    scene.world = world
    world.use_nodes = True
    nodes, links = world.node_tree.nodes, world.node_tree.links
    nodes.clear()
    coords = nodes.new("ShaderNodeTexCoord")  # a world's Generated: the ray's direction
    normalise = nodes.new("ShaderNodeVectorMath")
    normalise.operation = "NORMALIZE"
    links.new(coords.outputs["Generated"], normalise.inputs[0])
    direction = normalise.outputs["Vector"]
    xyz = nodes.new("ShaderNodeSeparateXYZ")
    links.new(direction, xyz.inputs[0])
    z = xyz.outputs["Z"]
    w = math_node(nodes, links, "SQRT", math_node(nodes, links, "MAXIMUM", z, value=0.0))

    horizon, zenith, gradient = colour_mix(nodes, links, w)
    horizon.default_value = (*sky["horizon"], 1.0)
    zenith.default_value = (*sky["zenith"], 1.0)

    dot = nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    links.new(direction, dot.inputs[0])
    dot.inputs[1].default_value = to_sun
    g = math_node(nodes, links, "MAXIMUM", dot.outputs["Value"], value=0.0)
    glow = math_node(nodes, links, "POWER", g, value=32.0)
    glow = math_node(nodes, links, "MULTIPLY", glow, value=0.08)
    glow_rgb = nodes.new("ShaderNodeVectorMath")
    glow_rgb.operation = "SCALE"
    glow_rgb.inputs[0].default_value = sun_radiance
    links.new(glow, glow_rgb.inputs["Scale"])
    above = nodes.new("ShaderNodeVectorMath")
    above.operation = "ADD"
    links.new(gradient, above.inputs[0])
    links.new(glow_rgb.outputs["Vector"], above.inputs[1])

    below = math_node(nodes, links, "LESS_THAN", z, value=0.0)
    sky_above, ground_below, pick = colour_mix(nodes, links, below)
    links.new(above.outputs["Vector"], sky_above)
    ground_below.default_value = (*[0.5 * c for c in ground], 1.0)

    background = nodes.new("ShaderNodeBackground")
    background.inputs["Strength"].default_value = 1.0
    links.new(pick, background.inputs["Color"])
    out = nodes.new("ShaderNodeOutputWorld")
    links.new(background.outputs["Background"], out.inputs["Surface"])
    # The sky is smooth (its sharpest feature, the glow, is tens of degrees wide): a 256 x 128
    # importance map guides the sampling of it as well as the automatic 1024 x 512 one, which
    # takes ~3 s of the render's set-up to build on 2 cores. Either is unbiased.
    world.cycles.sampling_method = "MANUAL"
    world.cycles.sample_map_resolution = 256


def add_haze(material, haze_colour, haze_per_m):
    """sparksim's distance haze on what the camera sees (renderer.cc, pbr_shading.cc):
    L t + haze (1 - t), t = exp(-haze_per_m * distance), for camera rays only (reflections and
    shadow rays see the surface itself)."""
    nodes, links = material.node_tree.nodes, material.node_tree.links
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL" and n.is_active_output)
    if not output.inputs["Surface"].links:
        return
    surface = output.inputs["Surface"].links[0].from_socket
    path = nodes.new("ShaderNodeLightPath")
    decay = math_node(nodes, links, "EXPONENT",
                      math_node(nodes, links, "MULTIPLY", path.outputs["Ray Length"],
                                value=-haze_per_m))
    # 1 - t on camera rays, 0 on every other ray.
    lost = math_node(nodes, links, "MULTIPLY", math_node(nodes, links, "SUBTRACT", 1.0, decay),
                     path.outputs["Is Camera Ray"])
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (*haze_colour, 1.0)
    emission.inputs["Strength"].default_value = 1.0
    mix = nodes.new("ShaderNodeMixShader")
    links.new(lost, mix.inputs["Fac"])
    links.new(surface, mix.inputs[1])
    links.new(emission.outputs["Emission"], mix.inputs[2])
    links.new(mix.outputs["Shader"], output.inputs["Surface"])
    # The haze is not a light: no light sampling of the track's triangles.
    material.cycles.emission_sampling = "NONE"


def principled(material):
    if not material.use_nodes:
        return None
    return next((n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)


def set_up_materials(sky, haze):
    coated = []
    for material in bpy.data.materials:
        bsdf = principled(material)
        if bsdf is None:
            continue
        role = material.name.rsplit("_", 1)[0]
        if role in ROLE_SPECULAR:
            bsdf.inputs["Specular IOR Level"].default_value = ROLE_SPECULAR[role]
        if material.name.startswith("livery_"):
            bsdf.inputs["Coat Weight"].default_value = 1.0
            bsdf.inputs["Coat Roughness"].default_value = 0.05
            bsdf.inputs["Coat IOR"].default_value = 1.5
            coated.append(material.name)
        if haze and sky["haze_per_m"] > 0.0:
            add_haze(material, sky["horizon"], sky["haze_per_m"])
    return coated


def set_up_camera(scene, gltf, scale):
    camera = bpy.data.objects.get("camera")
    if camera is None or camera.type != "CAMERA":
        sys.exit("cycles_render: the file has no node 'camera' (not from sparksim export-scene?)")
    scene.camera = camera
    node = next((n for n in gltf.get("nodes", []) if n.get("name") == "camera"), {})
    extras = node.get("extras", {})
    data = camera.data
    data.clip_start = 0.05
    data.clip_end = 1.0e5
    if "K" in extras and "width" in extras and "height" in extras:
        width, height = int(extras["width"]), int(extras["height"])
        fx, cx, fy, cy = extras["K"][0], extras["K"][2], extras["K"][4], extras["K"][5]
    else:  # the glTF camera alone: its aspect ratio and vertical field of view
        cam = gltf["cameras"][node.get("camera", 0)]["perspective"]
        height = 1080
        width = round(height * cam.get("aspectRatio", 16 / 9))
        fy = height / (2.0 * math.tan(cam["yfov"] / 2.0))
        fx, cx, cy = fy, (width - 1) / 2.0, (height - 1) / 2.0
        print("cycles_render: no intrinsics in the camera's extras; "
              f"{width}x{height} from its aspect ratio", file=sys.stderr)
    out_w, out_h = round(width * scale), round(height * scale)
    scene.render.resolution_x, scene.render.resolution_y = out_w, out_h
    scene.render.resolution_percentage = 100
    # A pinhole of focal length fy (px): Blender's vertical sensor fit, lens / sensor = fy / H.
    data.type = "PERSP"
    data.sensor_fit = "VERTICAL"
    data.sensor_height = 24.0
    data.lens = fy / height * data.sensor_height
    # Non-square pixels (fx != fy): Blender's pixel aspect, the larger side 1.
    aspect = fy / fx
    scene.render.pixel_aspect_x = max(aspect, 1.0)
    scene.render.pixel_aspect_y = max(1.0 / aspect, 1.0)
    # The principal point away from the centre ((W - 1) / 2, OpenCV's pixel centres): Blender's
    # shift, in units of the image's larger side; +x shifts the view right, +y up.
    larger = max(width, height)
    data.shift_x = -(cx - (width - 1) / 2.0) / larger
    data.shift_y = (cy - (height - 1) / 2.0) / larger
    return {"width": out_w, "height": out_h, "fx": fx * scale, "fy": fy * scale,
            "dist": extras.get("dist")}


def set_up_sun(gltf, sky):
    """The exported sun at sparksim's pbr irradiance; returns its direction and radiance."""
    sun = bpy.data.objects.get("sun")
    lights = gltf.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    if sun is None or sun.type != "LIGHT" or not lights:
        sys.exit("cycles_render: the file has no sun (not from sparksim export-scene?)")
    node = next(n for n in gltf["nodes"] if n.get("name") == "sun")
    light = lights[node["extensions"]["KHR_lights_punctual"]["light"]]
    colour = list(light.get("color", [1.0, 1.0, 1.0]))
    intensity = float(light.get("intensity", 1.0))
    sun.data.type = "SUN"
    sun.data.color = colour
    sun.data.energy = math.pi * intensity  # W/m^2: E_sun = pi * sun_radiance
    sun.data.angle = sky["sun_diameter_rad"]
    to_sun = sun.matrix_world.to_3x3().col[2].normalized()  # the light shines down its -z
    return list(to_sun), [c * intensity for c in colour], intensity


def ground_colour(gltf):
    """The ground plane's base colour (the material "ground_<rrggbb>"), linear RGB."""
    for m in gltf.get("materials", []):
        if m.get("name", "").startswith("ground_"):
            return m["pbrMetallicRoughness"]["baseColorFactor"][:3]
    return parse_colour("dry_grass")


class QuietStdout:
    """Blender's own log (the importer's, and a line per sample) to /dev/null meanwhile."""

    def __init__(self, quiet):
        self.quiet = quiet

    def __enter__(self):
        if self.quiet:
            sys.stdout.flush()
            self.saved = os.dup(1)
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, 1)
            os.close(null)
        return self

    def __exit__(self, *exc):
        if self.quiet:
            sys.stdout.flush()
            os.dup2(self.saved, 1)
            os.close(self.saved)
        return False


class SampleClock:
    """When Cycles starts sampling: its statistics say "Sample 0/N" after the scene's sync
    (meshes, BVH, shaders, the world's importance map)."""

    def __init__(self):
        self.first_sample = None

    def __call__(self, stats, *unused):
        if self.first_sample is None and "Sample " in str(stats):
            self.first_sample = time.perf_counter()


def write_png(path, rgb8):
    """An 8-bit RGB PNG of a (height, width, 3) uint8 array, top row first."""
    import zlib
    height, width, _ = rgb8.shape
    raw = b"".join(b"\x00" + rgb8[y].tobytes() for y in range(height))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))


def save_aces(scene, path, exposure):
    """sparksim's film on Cycles' linear image: ACES(exposure * L) (sparksim/sensor/tone.h),
    then the sRGB encoding rounded to the nearest code, as the renderer's SrgbQuantizer."""
    import tempfile
    import numpy as np
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.exr_codec = "NONE"
    with tempfile.TemporaryDirectory() as tmp:
        exr = os.path.join(tmp, "linear.exr")
        bpy.data.images["Render Result"].save_render(filepath=exr, scene=scene)
        image = bpy.data.images.load(exr)
        image.colorspace_settings.name = "Linear Rec.709"
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        bpy.data.images.remove(image)
    x = np.maximum(pixels.reshape(height, width, 4)[::-1, :, :3] * exposure, 0.0)
    y = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    srgb = np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1.0 / 2.4) - 0.055)
    write_png(path, np.clip(np.rint(srgb * 255.0), 0, 255).astype(np.uint8))


def cpu_name():
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return f"{line.split(':', 1)[1].strip()}, {os.cpu_count()} cores"
    except OSError:
        pass
    return f"{platform.machine()}, {os.cpu_count()} cores"


def main(argv):
    parser = argparse.ArgumentParser(
        description="Render a `sparksim export-scene` frame (.glb/.gltf) with Blender Cycles "
                    "on the CPU, lit and filmed as sparksim's pbr model")
    parser.add_argument("--scene", required=True, help="the frame, from sparksim export-scene")
    parser.add_argument("--out", required=True, help="the image (.png)")
    parser.add_argument("--samples", type=int, default=16, help="samples per pixel (16)")
    parser.add_argument("--bounces", type=int, default=1,
                        help="Cycles' total light bounces (1: direct light only, as sparksim)")
    parser.add_argument("--resolution-scale", type=float, default=1.0,
                        help="scale the camera's image size (0.5: 960x540)")
    parser.add_argument("--threads", type=int, default=0, help="render threads (0: all cores)")
    parser.add_argument("--adaptive-threshold", type=float, default=0.0,
                        help="Cycles' adaptive sampling: stop a pixel's samples at this noise "
                             "level (0: off, every pixel gets --samples)")
    parser.add_argument("--adaptive-min-samples", type=int, default=0,
                        help="with --adaptive-threshold: samples before a pixel may stop "
                             "(0: Cycles' own choice)")
    parser.add_argument("--json", help="write the timings and settings here")
    parser.add_argument("--scene-yaml",
                        help="the frame's scene file, for the sky colours, haze and the sun's "
                             "size (default: scenes/<the frame's scene>.yaml if there is one)")
    parser.add_argument("--tone", choices=("standard", "aces"), default="standard",
                        help="standard: Blender's 'Standard' view transform at --exposure "
                             "stops; aces: sparksim's own film (exposure 0.6, its ACES curve) "
                             "applied to Cycles' linear image")
    parser.add_argument("--exposure", type=float, default=DEFAULT_EXPOSURE_STOPS,
                        help="film exposure in stops under the Standard view transform "
                             f"(default {DEFAULT_EXPOSURE_STOPS:.3f}: mid-grey as sparksim's "
                             "exposure 0.6 and ACES curve)")
    parser.add_argument("--sun-angle-deg", type=float,
                        help="the sun's angular diameter (default: the scene's, 0.53 deg; "
                             "0: hard shadows, as sparksim's one shadow ray to the sun's centre)")
    parser.add_argument("--no-haze", action="store_true", help="leave out the distance haze")
    parser.add_argument("--verbose", action="store_true",
                        help="show Blender's own log (the importer's, Cycles' progress)")
    args = parser.parse_args(argv)
    if args.samples < 1 or args.bounces < 0 or args.threads < 0 or not args.resolution_scale > 0:
        parser.error("--samples >= 1, --bounces >= 0, --threads >= 0, --resolution-scale > 0")
    if args.sun_angle_deg is not None and not 0.0 <= args.sun_angle_deg <= 180.0:
        parser.error("--sun-angle-deg within [0, 180]")
    if not args.out.lower().endswith(".png"):
        parser.error("--out must be a .png file")

    if not os.path.isfile(args.scene):
        parser.error(f"--scene {args.scene}: no such file")
    try:
        gltf = read_glb_json(args.scene)
    except (ValueError, UnicodeDecodeError) as e:
        parser.error(f"--scene {args.scene}: not a glTF file ({e})")
    sky = read_sky(find_scene_yaml(args, gltf))
    if args.sun_angle_deg is not None:
        sky["sun_diameter_rad"] = math.radians(args.sun_angle_deg)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    start = time.perf_counter()
    # RAW: the light's intensity as given (set again below from the file itself).
    with QuietStdout(not args.verbose):
        result = bpy.ops.import_scene.gltf(filepath=os.path.abspath(args.scene),
                                           export_import_convert_lighting_mode="RAW")
    import_s = time.perf_counter() - start
    if "FINISHED" not in result:
        sys.exit(f"cycles_render: could not import {args.scene}")

    start = time.perf_counter()
    camera = set_up_camera(scene, gltf, args.resolution_scale)
    to_sun, sun_radiance, sun_intensity = set_up_sun(gltf, sky)
    build_world(scene, sky, to_sun, sun_radiance, ground_colour(gltf))
    coated = set_up_materials(sky, haze=not args.no_haze)

    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = args.samples
    cycles.use_adaptive_sampling = args.adaptive_threshold > 0.0
    if cycles.use_adaptive_sampling:
        cycles.adaptive_threshold = args.adaptive_threshold
        cycles.adaptive_min_samples = args.adaptive_min_samples
    cycles.use_denoising = False
    cycles.max_bounces = args.bounces
    for kind in ("diffuse", "glossy", "transmission"):  # none below the total
        setattr(cycles, kind + "_bounces", args.bounces)
    scene.render.threads_mode = "FIXED" if args.threads else "AUTO"
    if args.threads:
        scene.render.threads = args.threads
    scene.render.film_transparent = False
    scene.render.dither_intensity = 0.0
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = args.exposure
    scene.view_settings.gamma = 1.0
    scene.display_settings.display_device = "sRGB"
    settings = scene.render.image_settings
    settings.file_format = "PNG"
    settings.color_mode = "RGB"
    settings.color_depth = "8"
    setup_s = time.perf_counter() - start

    load_before = os.getloadavg()
    clock = SampleClock()
    bpy.app.handlers.render_stats.append(clock)
    with QuietStdout(not args.verbose):
        cpu_start = resource.getrusage(resource.RUSAGE_SELF)
        start = time.perf_counter()
        bpy.ops.render.render()
        end = time.perf_counter()
        cpu_end = resource.getrusage(resource.RUSAGE_SELF)
    render_cpu_s = ((cpu_end.ru_utime + cpu_end.ru_stime)
                    - (cpu_start.ru_utime + cpu_start.ru_stime))
    bpy.app.handlers.render_stats.remove(clock)
    render_s = end - start
    sync_s = clock.first_sample - start if clock.first_sample else None
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    if args.tone == "aces":
        save_aces(scene, os.path.abspath(args.out), SPARKSIM_EXPOSURE)
    else:
        bpy.data.images["Render Result"].save_render(filepath=os.path.abspath(args.out),
                                                     scene=scene)

    report = {
        "scene": args.scene,
        "out": args.out,
        "blender_version": bpy.app.version_string,
        "import_s": round(import_s, 3),
        "setup_s": round(setup_s, 3),
        "render_s": round(render_s, 3),
        # of which the scene's sync before the first sample, and the sampling itself
        "render_sync_s": None if sync_s is None else round(sync_s, 3),
        "render_sampling_s": None if sync_s is None else round(render_s - sync_s, 3),
        # the CPU time of all of Blender's threads meanwhile (user + system): what the render
        # cost the cores, less sensitive than render_s to other work sharing them
        "render_cpu_s": round(render_cpu_s, 3),
        "samples": args.samples,
        "adaptive_threshold": args.adaptive_threshold,
        "adaptive_min_samples": args.adaptive_min_samples,
        "bounces": args.bounces,
        "resolution": [camera["width"], camera["height"]],
        "threads": scene.render.threads,  # the number Cycles renders with
        "threads_requested": args.threads,
        "device": "CPU",
        "cpu": cpu_name(),
        # the machine's load (1, 5, 15 min) when the render began: other work on the cores
        "load_average": [round(v, 2) for v in load_before],
        "tone": args.tone,
        "view_transform": "Standard" if args.tone == "standard" else "sparksim ACES, exposure 0.6",
        "exposure_stops": round(args.exposure, 4) if args.tone == "standard" else None,
        "sun_strength_w_m2": round(math.pi * sun_intensity, 4),
        "sun_angle_deg": round(math.degrees(sky["sun_diameter_rad"]), 4),
        "sky_yaml": sky["source"],
        "haze_per_m": 0.0 if args.no_haze else sky["haze_per_m"],
        "coated_materials": coated,
        "lens_distortion_ignored": camera["dist"],
    }
    print(f"cycles_render: {camera['width']}x{camera['height']}, {args.samples} samples, "
          f"{args.bounces} bounces, {scene.render.threads} threads: import {import_s:.2f} s, "
          f"render {render_s:.2f} s"
          + ("" if sync_s is None else f" ({sync_s:.2f} s before the first sample)")
          + f" -> {args.out}", file=sys.stderr)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(report, f, indent=2)
            f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
