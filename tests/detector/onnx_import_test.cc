// The ONNX import's folding on small hand-built graphs with known answers: a run-time shape
// chain ending in Slice's INT64_MAX ("to the end") folds to what OpenCV can run and keeps the
// whole tensor; Identity and Expand of constants fold; an attention-like Mul(MatMul, s) is
// rewritten into the same function.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <onnx/onnx_pb.h>
#include <opencv2/dnn.hpp>
#include <unistd.h>

#include "sparksim/detector/onnx_import.h"

namespace sparksim {
namespace {

using onnx::NodeProto;
using onnx::TensorProto;

TensorProto Int64s(const std::string& name, const std::vector<std::int64_t>& v) {
  TensorProto t;
  t.set_name(name);
  t.set_data_type(TensorProto::INT64);
  t.add_dims(static_cast<std::int64_t>(v.size()));
  for (std::int64_t x : v) t.add_int64_data(x);
  return t;
}

TensorProto Int64Scalar(const std::string& name, std::int64_t v) {
  TensorProto t = Int64s(name, {v});
  t.clear_dims();
  return t;
}

TensorProto Floats(const std::string& name, const std::vector<std::int64_t>& dims,
                   const std::vector<float>& v) {
  TensorProto t;
  t.set_name(name);
  t.set_data_type(TensorProto::FLOAT);
  for (std::int64_t d : dims) t.add_dims(d);
  for (float x : v) t.add_float_data(x);
  return t;
}

NodeProto Node(const std::string& op, std::vector<std::string> in, const std::string& out) {
  NodeProto n;
  n.set_op_type(op);
  n.set_name(out);
  for (const std::string& i : in) n.add_input(i);
  n.add_output(out);
  return n;
}

void AddValue(onnx::ValueInfoProto* vi, const std::string& name,
              const std::vector<std::int64_t>& dims) {
  vi->set_name(name);
  auto* t = vi->mutable_type()->mutable_tensor_type();
  t->set_elem_type(TensorProto::FLOAT);
  for (std::int64_t d : dims) t->mutable_shape()->add_dim()->set_dim_value(d);
}

// x (1, 3, 4, 4) -> graph -> y; written to a temporary file.
std::string WriteModel(const std::vector<NodeProto>& nodes,
                       const std::vector<TensorProto>& initializers,
                       const std::vector<std::int64_t>& out_dims, const std::string& tag) {
  onnx::ModelProto m;
  m.set_ir_version(8);
  m.add_opset_import()->set_version(13);
  auto* g = m.mutable_graph();
  g->set_name("g");
  for (const NodeProto& n : nodes) *g->add_node() = n;
  for (const TensorProto& t : initializers) *g->add_initializer() = t;
  AddValue(g->add_input(), "x", {1, 3, 4, 4});
  AddValue(g->add_output(), "y", out_dims);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("sparksim_onnx_" + tag + "_" + std::to_string(getpid()) + ".onnx"))
                               .string();
  std::string bytes;
  m.SerializeToString(&bytes);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  return path;
}

cv::Mat Input() {
  const int dims[] = {1, 3, 4, 4};
  cv::Mat x(4, dims, CV_32F);
  for (int i = 0; i < 48; ++i) x.ptr<float>()[i] = 0.25f * i - 3.0f;
  return x;
}

cv::Mat RunWithOpenCv(const OnnxImport& imp) {
  cv::dnn::Net net = cv::dnn::readNetFromONNX(imp.bytes.data(), imp.bytes.size());
  net.setInput(Input());
  return net.forward().clone();
}

TEST(OnnxImport, AShapeChainIntoSliceEndsFoldsWithInt64MaxKept) {
  // ends = Concat(Unsqueeze(Gather(Shape(x), 2)), [INT64_MAX]) = [4, INT64_MAX]: rows 0..3 and
  // columns 1 to the end.
  const std::int64_t to_end = std::numeric_limits<std::int64_t>::max();
  const std::string path = WriteModel(
      {Node("Shape", {"x"}, "shape"), Node("Gather", {"shape", "two"}, "h"),
       Node("Unsqueeze", {"h", "zero"}, "h1"), Node("Concat", {"h1", "to_end"}, "ends"),
       Node("Slice", {"x", "starts", "ends", "axes"}, "y")},
      {Int64Scalar("two", 2), Int64s("zero", {0}), Int64s("to_end", {to_end}),
       Int64s("starts", {0, 1}), Int64s("axes", {2, 3})},
      {1, 3, 4, 3}, "slice");
  const OnnxImport imp = ImportOnnxModel(path);
  std::filesystem::remove(path);
  ASSERT_FALSE(imp.changes.empty());
  const cv::Mat y = RunWithOpenCv(imp);
  ASSERT_EQ(y.total(), 36u);  // 1 x 3 x 4 x 3: columns 1..3 of every row
  const cv::Mat x = Input();
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(y.ptr<float>()[(c * 4 + r) * 3 + k], x.ptr<float>()[(c * 4 + r) * 4 + k + 1]);
      }
    }
  }
}

TEST(OnnxImport, TheAttentionRewriteComputesTheSameFunction) {
  // y = (x @ w) * 0.125 with w (4, 4): rewritten to (x * 0.125) @ w.
  std::vector<float> w(16);
  for (int i = 0; i < 16; ++i) w[i] = 0.5f * ((i * 7) % 5) - 1.0f;
  const std::string path =
      WriteModel({Node("MatMul", {"x", "w"}, "p"), Node("Mul", {"p", "s"}, "y")},
                 {Floats("w", {4, 4}, w), Floats("s", {}, {0.125f})}, {1, 3, 4, 4}, "attn");
  OnnxImportOptions plain;
  plain.safe_attention = false;
  const OnnxImport as_is = ImportOnnxModel(path, plain);
  const OnnxImport safe = ImportOnnxModel(path);
  std::filesystem::remove(path);
  ASSERT_EQ(safe.changes.size(), 1u);
  EXPECT_NE(safe.changes[0].find("attention"), std::string::npos);
  EXPECT_TRUE(as_is.changes.empty());
  const cv::Mat a = RunWithOpenCv(as_is), b = RunWithOpenCv(safe);
  // Exact here: 0.125 is a power of two, so scaling before or after the product is the same.
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  const cv::Mat x = Input();
  float expected = 0.0f;  // y[0, 0, 0, 0]
  for (int k = 0; k < 4; ++k) expected += x.ptr<float>()[k] * w[k * 4];
  EXPECT_FLOAT_EQ(b.ptr<float>()[0], expected * 0.125f);
}

TEST(OnnxImport, IdentityAndExpandOfConstantsFold) {
  // y = x + Expand(Identity(c), [1, 3, 4, 4]) with c (4,): a trailing broadcast.
  const std::string path = WriteModel(
      {Node("Identity", {"c"}, "ci"), Node("Expand", {"ci", "shape"}, "ce"),
       Node("Add", {"x", "ce"}, "y")},
      {Floats("c", {4}, {1.0f, 2.0f, 3.0f, 4.0f}), Int64s("shape", {1, 3, 4, 4})}, {1, 3, 4, 4},
      "expand");
  const OnnxImport imp = ImportOnnxModel(path);
  std::filesystem::remove(path);
  EXPECT_EQ(imp.nodes_after, 1);  // only the Add is left
  const cv::Mat y = RunWithOpenCv(imp), x = Input();
  for (int i = 0; i < 48; ++i) EXPECT_FLOAT_EQ(y.ptr<float>()[i], x.ptr<float>()[i] + 1 + i % 4);
}

}  // namespace
}  // namespace sparksim
