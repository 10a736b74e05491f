// Where the shipped data is found: the scenes, scenarios, cameras, the car, the models, the
// oracle presets and the plot scripts, under the names they have in the source tree
// (scenes/, scenarios/, assets/cameras/, assets/eav24/eav24.glb, assets/models/,
// detector/presets/, tools/plot_sweep.py). `cmake --install` puts them, in the same layout,
// into <prefix>/share/sparksim/, so the references between the YAML files (relative to the
// file that makes them: `scene: ../scenes/esses.yaml`) hold there too.
#pragma once

#include <string>

namespace sparksim {

// `path` itself when it is empty, absolute or exists as given (relative to the current
// directory: run from the source tree, every default is the file it always was); otherwise
// the first of these data directories that holds it:
//   1. $SPARKSIM_DATA_DIR, when set;
//   2. the installed layout beside the running code: <prefix>/share/sparksim/ for
//      <prefix>/bin/sparksim, and for the Python module in <prefix>/lib/python3/dist-packages/
//      (the relative paths from GNUInstallDirs, fixed at configure time: a moved prefix works);
//   3. the source tree of a build tree: SOURCE/ for SOURCE/BUILD/sim/sparksim or
//      SOURCE/BUILD/python/sparksim*.so, when SOURCE/BUILD/CMakeCache.txt exists.
// `path` unchanged when none holds it: the loader's error then names it as it was given. The
// running code is the executable (/proc/self/exe) or the shared object this code is linked
// into (the Python module, found by dladdr).
std::string FindData(const std::string& path);

}  // namespace sparksim
