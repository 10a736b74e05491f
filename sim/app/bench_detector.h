// `sparksim bench pnp` and `sparksim bench detector`: the SPARK detector's latency.
#pragma once

#include <string>

namespace sparksim {

// Registers the Google Benchmark runs; `source_dir` is the repository root.
void RegisterPnpBenchmarks(const std::string& source_dir);
// Detector benchmarks: the fixtures, the shipped model, and every .onnx model in `models_dir`
// (empty: none).
void RegisterDetectorBenchmarks(const std::string& source_dir, const std::string& models_dir);

}  // namespace sparksim
