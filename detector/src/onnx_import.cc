#include "sparksim/detector/onnx_import.h"

#include <onnx/defs/schema.h>
#include <onnx/onnx_pb.h>
#include <onnx/shape_inference/implementation.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>

namespace sparksim {
namespace {

// ---- Python literals of Ultralytics' metadata ----------------------------------------------

class LiteralParser {
 public:
  LiteralParser(const std::string& key, const std::string& text) : key_(key), text_(text) {}

  long long Int() {
    Skip();
    std::size_t start = pos_;
    if (pos_ < text_.size() && (text_[pos_] == '-' || text_[pos_] == '+')) ++pos_;
    while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    if (pos_ == start || (pos_ == start + 1 && !std::isdigit(static_cast<unsigned char>(
                                                   text_[start])))) {
      Fail("expected an integer");
    }
    const std::string digits = text_.substr(start, pos_ - start);
    if (digits.size() > 12) Fail("integer out of range");
    return std::stoll(digits);
  }

  std::string String() {
    Skip();
    if (pos_ >= text_.size() || (text_[pos_] != '\'' && text_[pos_] != '"')) {
      Fail("expected a quoted string");
    }
    const char quote = text_[pos_++];
    std::string out;
    while (pos_ < text_.size() && text_[pos_] != quote) {
      char c = text_[pos_++];
      if (c == '\\' && pos_ < text_.size()) c = text_[pos_++];
      out += c;
    }
    if (pos_ >= text_.size()) Fail("unterminated string");
    ++pos_;
    return out;
  }

  // [a, b, ...] or a bare integer (a square imgsz).
  std::vector<long long> IntList() {
    Skip();
    std::vector<long long> out;
    if (pos_ < text_.size() && (text_[pos_] == '[' || text_[pos_] == '(')) {
      const char close = text_[pos_] == '[' ? ']' : ')';
      ++pos_;
      while (!Peek(close)) {
        out.push_back(Int());
        if (!Peek(close)) Expect(',');
      }
      Expect(close);
      if (out.empty()) Fail("empty list");
    } else {
      out.push_back(Int());
    }
    End();
    return out;
  }

  // {0: 'car', 1: 'truck'}: names by index, contiguous from 0.
  std::vector<std::string> IndexedNames() {
    Expect('{');
    std::map<long long, std::string> names;
    while (!Peek('}')) {
      const long long index = Int();
      Expect(':');
      names[index] = String();
      if (!Peek('}')) Expect(',');
    }
    Expect('}');
    End();
    std::vector<std::string> out;
    for (const auto& [index, name] : names) {
      if (index != static_cast<long long>(out.size())) Fail("class indices are not 0, 1, 2, ..");
      out.push_back(name);
    }
    return out;
  }

 private:
  void Skip() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  bool Peek(char c) {
    Skip();
    return pos_ < text_.size() && text_[pos_] == c;
  }
  void Expect(char c) {
    if (!Peek(c)) Fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  void End() {
    Skip();
    if (pos_ != text_.size()) Fail("unexpected text after the value");
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw std::invalid_argument("metadata '" + key_ + "': " + what + " at character " +
                                std::to_string(pos_) + " of \"" + text_ + "\"");
  }

  std::string key_;
  const std::string& text_;
  std::size_t pos_ = 0;
};

int PositiveInt(const std::string& key, long long v) {
  if (v < 1 || v > 1000000) {
    throw std::invalid_argument("metadata '" + key + "': " + std::to_string(v) +
                                " is not a positive size");
  }
  return static_cast<int>(v);
}

// ---- Constant tensors for folding ------------------------------------------------------------

using onnx::AttributeProto;
using onnx::GraphProto;
using onnx::ModelProto;
using onnx::NodeProto;
using onnx::TensorProto;

// A constant: values as double (exact for int64 |v| < 2^53 and for int32/bool/float32), the ONNX
// element type and the shape.
struct Const {
  int type = TensorProto::FLOAT;
  std::vector<std::int64_t> shape;
  std::vector<double> v;
  std::int64_t Size() const {
    return std::accumulate(shape.begin(), shape.end(), std::int64_t{1},
                           std::multiplies<std::int64_t>());
  }
};

bool IsSupportedType(int type) {
  return type == TensorProto::FLOAT || type == TensorProto::DOUBLE ||
         type == TensorProto::INT64 || type == TensorProto::INT32 || type == TensorProto::BOOL;
}

bool IsInteger(int type) { return type != TensorProto::FLOAT && type != TensorProto::DOUBLE; }

// Rounds a value to the element type.
double ToType(double x, int type) {
  switch (type) {
    case TensorProto::FLOAT:
      return static_cast<double>(static_cast<float>(x));
    case TensorProto::BOOL:
      return x != 0.0 ? 1.0 : 0.0;
    case TensorProto::INT32:
    case TensorProto::INT64:
      return std::trunc(x);
    default:
      return x;
  }
}

template <typename T>
void ReadRaw(const std::string& raw, std::vector<double>* out) {
  const std::size_t n = raw.size() / sizeof(T);
  out->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    T value;
    std::memcpy(&value, raw.data() + i * sizeof(T), sizeof(T));
    (*out)[i] = static_cast<double>(value);
  }
}

// Reads an initializer; false for an element type or storage not handled (external data).
bool ReadTensor(const TensorProto& t, Const* out) {
  if (!IsSupportedType(t.data_type()) || t.data_location() == TensorProto::EXTERNAL) return false;
  out->type = t.data_type();
  out->shape.assign(t.dims().begin(), t.dims().end());
  std::vector<double>& v = out->v;
  v.clear();
  if (t.has_raw_data()) {
    switch (t.data_type()) {
      case TensorProto::FLOAT: ReadRaw<float>(t.raw_data(), &v); break;
      case TensorProto::DOUBLE: ReadRaw<double>(t.raw_data(), &v); break;
      case TensorProto::INT64: ReadRaw<std::int64_t>(t.raw_data(), &v); break;
      case TensorProto::INT32: ReadRaw<std::int32_t>(t.raw_data(), &v); break;
      case TensorProto::BOOL: ReadRaw<std::uint8_t>(t.raw_data(), &v); break;
    }
  } else {
    switch (t.data_type()) {
      case TensorProto::FLOAT: v.assign(t.float_data().begin(), t.float_data().end()); break;
      case TensorProto::DOUBLE: v.assign(t.double_data().begin(), t.double_data().end()); break;
      case TensorProto::INT64: v.assign(t.int64_data().begin(), t.int64_data().end()); break;
      default: v.assign(t.int32_data().begin(), t.int32_data().end()); break;  // int32, bool
    }
  }
  return static_cast<std::int64_t>(v.size()) == out->Size();
}

// `x` as T, saturated at T's limits for integers (INT64_MAX, "to the end" in Slice ends, is
// 2^63 as a double, which does not convert back).
template <typename T>
T Saturate(double x) {
  if constexpr (std::is_integral_v<T>) {
    if (!(x > static_cast<double>(std::numeric_limits<T>::min()))) {
      return std::numeric_limits<T>::min();
    }
    if (!(x < static_cast<double>(std::numeric_limits<T>::max()))) {
      return std::numeric_limits<T>::max();
    }
  }
  return static_cast<T>(x);
}

template <typename T>
std::string WriteRaw(const std::vector<double>& v) {
  std::string raw(v.size() * sizeof(T), '\0');
  for (std::size_t i = 0; i < v.size(); ++i) {
    const T value = Saturate<T>(v[i]);
    std::memcpy(raw.data() + i * sizeof(T), &value, sizeof(T));
  }
  return raw;
}

TensorProto WriteTensor(const Const& c, const std::string& name) {
  TensorProto t;
  t.set_name(name);
  t.set_data_type(c.type);
  for (std::int64_t d : c.shape) t.add_dims(d);
  switch (c.type) {
    case TensorProto::FLOAT: t.set_raw_data(WriteRaw<float>(c.v)); break;
    case TensorProto::DOUBLE: t.set_raw_data(WriteRaw<double>(c.v)); break;
    case TensorProto::INT64: t.set_raw_data(WriteRaw<std::int64_t>(c.v)); break;
    case TensorProto::INT32: t.set_raw_data(WriteRaw<std::int32_t>(c.v)); break;
    case TensorProto::BOOL: t.set_raw_data(WriteRaw<std::uint8_t>(c.v)); break;
  }
  return t;
}

const AttributeProto* FindAttribute(const NodeProto& n, const std::string& name) {
  for (const AttributeProto& a : n.attribute()) {
    if (a.name() == name) return &a;
  }
  return nullptr;
}

std::int64_t IntAttribute(const NodeProto& n, const std::string& name, std::int64_t fallback) {
  const AttributeProto* a = FindAttribute(n, name);
  return a ? a->i() : fallback;
}

std::vector<std::int64_t> IntsAttribute(const NodeProto& n, const std::string& name) {
  const AttributeProto* a = FindAttribute(n, name);
  if (!a) return {};
  return {a->ints().begin(), a->ints().end()};
}

std::vector<std::int64_t> Strides(const std::vector<std::int64_t>& shape) {
  std::vector<std::int64_t> s(shape.size(), 1);
  for (int d = static_cast<int>(shape.size()) - 2; d >= 0; --d) s[d] = s[d + 1] * shape[d + 1];
  return s;
}

// An axis in [0, rank); throws std::out_of_range (the node is then left to the runtime).
std::int64_t NormaliseAxis(std::int64_t axis, std::size_t rank) {
  if (axis < 0) axis += static_cast<std::int64_t>(rank);
  if (axis < 0 || axis >= static_cast<std::int64_t>(rank)) throw std::out_of_range("axis");
  return axis;
}

constexpr std::int64_t kMaxFoldedElements = 1 << 24;

// numpy broadcasting of two shapes; empty optional when incompatible.
std::optional<std::vector<std::int64_t>> Broadcast(const std::vector<std::int64_t>& a,
                                                   const std::vector<std::int64_t>& b) {
  const std::size_t rank = std::max(a.size(), b.size());
  std::vector<std::int64_t> out(rank);
  for (std::size_t i = 0; i < rank; ++i) {
    const std::int64_t da = i < rank - a.size() ? 1 : a[i - (rank - a.size())];
    const std::int64_t db = i < rank - b.size() ? 1 : b[i - (rank - b.size())];
    if (da != db && da != 1 && db != 1) return std::nullopt;
    out[i] = std::max(da, db);
  }
  return out;
}

// The value of `c` broadcast to `shape` (which Broadcast(c.shape, shape) == shape).
Const BroadcastTo(const Const& c, const std::vector<std::int64_t>& shape) {
  Const out;
  out.type = c.type;
  out.shape = shape;
  const std::size_t rank = shape.size();
  std::vector<std::int64_t> padded(rank, 1);
  std::copy(c.shape.begin(), c.shape.end(), padded.begin() + (rank - c.shape.size()));
  const std::vector<std::int64_t> in_strides = Strides(padded);
  const std::vector<std::int64_t> out_strides = Strides(shape);
  out.v.resize(out.Size());
  for (std::int64_t i = 0; i < out.Size(); ++i) {
    std::int64_t rest = i, src = 0;
    for (std::size_t d = 0; d < rank; ++d) {
      const std::int64_t idx = rest / out_strides[d];
      rest %= out_strides[d];
      if (padded[d] != 1) src += idx * in_strides[d];
    }
    out.v[i] = c.v[src];
  }
  return out;
}

// The folded value of a node whose inputs are all constants; nullopt when the op is not folded.
std::optional<Const> Evaluate(const NodeProto& n, const std::vector<const Const*>& in) {
  const std::string& op = n.op_type();
  auto input = [&](std::size_t k) -> const Const* { return k < in.size() ? in[k] : nullptr; };
  if (op == "Add" || op == "Sub" || op == "Mul" || op == "Div") {
    if (in.size() != 2 || in[0]->type != in[1]->type) return std::nullopt;
    const auto shape = Broadcast(in[0]->shape, in[1]->shape);
    if (!shape) return std::nullopt;
    const Const a = BroadcastTo(*in[0], *shape), b = BroadcastTo(*in[1], *shape);
    Const out = a;
    for (std::size_t i = 0; i < out.v.size(); ++i) {
      const double x = a.v[i], y = b.v[i];
      double r = op == "Add" ? x + y : op == "Sub" ? x - y : op == "Mul" ? x * y : 0.0;
      if (op == "Div") {
        if (IsInteger(out.type) && y == 0.0) return std::nullopt;
        r = x / y;  // integer division truncates (ToType), as ONNX Runtime's
      }
      out.v[i] = ToType(r, out.type);
    }
    return out;
  }
  if (op == "Cast") {
    const int to = static_cast<int>(IntAttribute(n, "to", 0));
    if (!IsSupportedType(to)) return std::nullopt;
    Const out = *in[0];
    out.type = to;
    for (double& x : out.v) x = ToType(x, to);
    return out;
  }
  if (op == "Identity") return *in[0];
  if (op == "Expand") {
    if (!input(1)) return std::nullopt;
    std::vector<std::int64_t> shape;
    for (double d : input(1)->v) shape.push_back(Saturate<std::int64_t>(d));
    const auto out = Broadcast(in[0]->shape, shape);
    if (!out) return std::nullopt;
    Const probe;
    probe.shape = *out;
    if (probe.Size() > kMaxFoldedElements) return std::nullopt;
    return BroadcastTo(*in[0], *out);
  }
  if (op == "Gather") {
    if (!input(1)) return std::nullopt;
    const Const& data = *in[0];
    const Const& idx = *input(1);
    const std::int64_t axis = NormaliseAxis(IntAttribute(n, "axis", 0), data.shape.size());
    Const out;
    out.type = data.type;
    out.shape.assign(data.shape.begin(), data.shape.begin() + axis);
    out.shape.insert(out.shape.end(), idx.shape.begin(), idx.shape.end());
    out.shape.insert(out.shape.end(), data.shape.begin() + axis + 1, data.shape.end());
    const std::int64_t outer = std::accumulate(data.shape.begin(), data.shape.begin() + axis,
                                               std::int64_t{1}, std::multiplies<std::int64_t>());
    const std::int64_t inner =
        std::accumulate(data.shape.begin() + axis + 1, data.shape.end(), std::int64_t{1},
                        std::multiplies<std::int64_t>());
    const std::int64_t dim = data.shape[axis];
    for (std::int64_t o = 0; o < outer; ++o) {
      for (double k : idx.v) {
        std::int64_t j = static_cast<std::int64_t>(k);
        if (j < 0) j += dim;
        if (j < 0 || j >= dim) return std::nullopt;
        for (std::int64_t i = 0; i < inner; ++i) out.v.push_back(data.v[(o * dim + j) * inner + i]);
      }
    }
    return out;
  }
  if (op == "Concat") {
    const std::int64_t axis = NormaliseAxis(IntAttribute(n, "axis", 0), in[0]->shape.size());
    Const out;
    out.type = in[0]->type;
    out.shape = in[0]->shape;
    out.shape[axis] = 0;
    for (const Const* c : in) {
      if (!c || c->type != out.type || c->shape.size() != out.shape.size()) return std::nullopt;
      for (std::size_t d = 0; d < out.shape.size(); ++d) {
        if (static_cast<std::int64_t>(d) != axis && c->shape[d] != in[0]->shape[d]) {
          return std::nullopt;
        }
      }
      out.shape[axis] += c->shape[axis];
    }
    const std::int64_t outer = std::accumulate(out.shape.begin(), out.shape.begin() + axis,
                                               std::int64_t{1}, std::multiplies<std::int64_t>());
    for (std::int64_t o = 0; o < outer; ++o) {
      for (const Const* c : in) {
        const std::int64_t chunk = c->Size() / std::max<std::int64_t>(outer, 1);
        out.v.insert(out.v.end(), c->v.begin() + o * chunk, c->v.begin() + (o + 1) * chunk);
      }
    }
    return out;
  }
  if (op == "Unsqueeze" || op == "Squeeze") {
    std::vector<std::int64_t> axes = IntsAttribute(n, "axes");
    if (const Const* a = input(1)) {
      for (double x : a->v) axes.push_back(static_cast<std::int64_t>(x));
    }
    Const out = *in[0];
    if (op == "Unsqueeze") {
      const std::size_t rank = out.shape.size() + axes.size();
      for (std::int64_t& a : axes) a = NormaliseAxis(a, rank);
      std::sort(axes.begin(), axes.end());
      for (std::int64_t a : axes) out.shape.insert(out.shape.begin() + a, 1);
    } else {
      std::set<std::int64_t> drop;
      for (std::int64_t a : axes) drop.insert(NormaliseAxis(a, out.shape.size()));
      std::vector<std::int64_t> shape;
      for (std::size_t d = 0; d < out.shape.size(); ++d) {
        const bool squeeze = axes.empty() ? out.shape[d] == 1 : drop.count(d) > 0;
        if (!squeeze) shape.push_back(out.shape[d]);
      }
      out.shape = shape;
    }
    return out;
  }
  if (op == "Reshape") {
    if (!input(1)) return std::nullopt;  // Reshape-1 (the shape as an attribute): not folded
    const Const& shape = *input(1);
    Const out = *in[0];
    out.shape.clear();
    std::int64_t known = 1, infer = -1;
    for (std::size_t d = 0; d < shape.v.size(); ++d) {
      std::int64_t s = static_cast<std::int64_t>(shape.v[d]);
      if (s == 0 && !IntAttribute(n, "allowzero", 0) && d < in[0]->shape.size()) s = in[0]->shape[d];
      if (s == -1) infer = static_cast<std::int64_t>(d);
      out.shape.push_back(s);
      if (s != -1) known *= s;
    }
    if (infer >= 0) out.shape[infer] = known ? in[0]->Size() / known : 0;
    if (out.Size() != in[0]->Size()) return std::nullopt;
    return out;
  }
  if (op == "Slice") {
    const Const& data = *in[0];
    std::vector<std::int64_t> starts, ends, axes, steps;
    if (in.size() >= 3) {
      if (!input(1) || !input(2)) return std::nullopt;
      for (double x : in[1]->v) starts.push_back(Saturate<std::int64_t>(x));
      for (double x : in[2]->v) ends.push_back(Saturate<std::int64_t>(x));
      if (const Const* a = input(3)) for (double x : a->v) axes.push_back(Saturate<std::int64_t>(x));
      if (const Const* s = input(4)) for (double x : s->v) steps.push_back(Saturate<std::int64_t>(x));
    } else {
      starts = IntsAttribute(n, "starts");
      ends = IntsAttribute(n, "ends");
      axes = IntsAttribute(n, "axes");
    }
    const std::size_t rank = data.shape.size();
    if (axes.empty()) for (std::size_t i = 0; i < starts.size(); ++i) axes.push_back(i);
    if (steps.empty()) steps.assign(starts.size(), 1);
    if (ends.size() != starts.size() || axes.size() != starts.size() ||
        steps.size() != starts.size()) {
      return std::nullopt;
    }
    std::vector<std::int64_t> begin(rank, 0), step(rank, 1), count = data.shape;
    for (std::size_t i = 0; i < starts.size(); ++i) {
      const std::int64_t a = NormaliseAxis(axes[i], rank), dim = data.shape[a];
      if (steps[i] <= 0) return std::nullopt;  // (negative steps are not folded)
      // Saturated "to the end" values stay far outside [0, dim] after the shift.
      std::int64_t s = starts[i] < 0 ? std::max(starts[i], -dim - 1) + dim : starts[i];
      std::int64_t e = ends[i] < 0 ? std::max(ends[i], -dim - 1) + dim : ends[i];
      s = std::clamp<std::int64_t>(s, 0, dim);
      e = std::clamp<std::int64_t>(e, 0, dim);
      begin[a] = s;
      step[a] = steps[i];
      count[a] = e > s ? (e - s + steps[i] - 1) / steps[i] : 0;
    }
    Const out;
    out.type = data.type;
    out.shape = count;
    const std::vector<std::int64_t> in_strides = Strides(data.shape), out_strides = Strides(count);
    for (std::int64_t i = 0; i < out.Size(); ++i) {
      std::int64_t rest = i, src = 0;
      for (std::size_t d = 0; d < rank; ++d) {
        const std::int64_t idx = rest / out_strides[d];
        rest %= out_strides[d];
        src += (begin[d] + idx * step[d]) * in_strides[d];
      }
      out.v.push_back(data.v[src]);
    }
    return out;
  }
  if (op == "Range") {
    if (in.size() != 3 || !in[1] || !in[2]) return std::nullopt;
    const double start = in[0]->v.at(0), limit = in[1]->v.at(0), delta = in[2]->v.at(0);
    if (delta == 0.0) return std::nullopt;
    Const out;
    out.type = in[0]->type;
    const std::int64_t count =
        std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil((limit - start) / delta)));
    if (count > kMaxFoldedElements) return std::nullopt;
    out.shape = {count};
    for (std::int64_t i = 0; i < count; ++i) out.v.push_back(ToType(start + i * delta, out.type));
    return out;
  }
  if (op == "ConstantOfShape") {
    Const out;
    out.type = TensorProto::FLOAT;
    double value = 0.0;
    if (const AttributeProto* a = FindAttribute(n, "value")) {
      Const c;
      if (!ReadTensor(a->t(), &c) || c.v.size() != 1) return std::nullopt;
      out.type = c.type;
      value = c.v[0];
    }
    for (double d : in[0]->v) out.shape.push_back(static_cast<std::int64_t>(d));
    if (out.Size() > kMaxFoldedElements) return std::nullopt;
    out.v.assign(out.Size(), value);
    return out;
  }
  return std::nullopt;
}

const std::unordered_set<std::string> kFoldedOps = {
    "Add",     "Sub",   "Mul",   "Div",   "Cast",           "Gather",   "Concat", "Unsqueeze",
    "Squeeze", "Reshape", "Slice", "Range", "ConstantOfShape", "Identity", "Expand"};

// ---- The graph ------------------------------------------------------------------------------

// Static shapes of the graph's values from ONNX shape inference (-1 for an unknown dimension).
std::unordered_map<std::string, std::vector<std::int64_t>> InferStaticShapes(ModelProto* model) {
  model->mutable_graph()->clear_value_info();
  try {
    onnx::shape_inference::InferShapes(*model, onnx::OpSchemaRegistry::Instance(),
                                       onnx::ShapeInferenceOptions(false, 0, false));
  } catch (const std::exception&) {
    // Inference stopped at a node it cannot type: the shapes found so far are still used.
  }
  std::unordered_map<std::string, std::vector<std::int64_t>> shapes;
  auto add = [&](const onnx::ValueInfoProto& vi) {
    if (!vi.type().has_tensor_type() || !vi.type().tensor_type().has_shape()) return;
    std::vector<std::int64_t> s;
    for (const auto& d : vi.type().tensor_type().shape().dim()) {
      s.push_back(d.has_dim_value() ? d.dim_value() : -1);
    }
    shapes[vi.name()] = s;
  };
  const GraphProto& g = model->graph();
  for (const auto& vi : g.input()) add(vi);
  for (const auto& vi : g.value_info()) add(vi);
  for (const auto& vi : g.output()) add(vi);
  return shapes;
}

bool IsStatic(const std::vector<std::int64_t>& shape) {
  return std::all_of(shape.begin(), shape.end(), [](std::int64_t d) { return d >= 0; });
}

class GraphRewriter {
 public:
  explicit GraphRewriter(ModelProto* model) : model_(model), g_(model->mutable_graph()) {
    for (const auto& o : g_->output()) graph_outputs_.insert(o.name());
    ReadInitializers();
  }

  int ConstantsToInitializers() {
    return NodesToInitializers([](const NodeProto& n) -> std::optional<TensorProto> {
      const AttributeProto* value = FindAttribute(n, "value");
      if (n.op_type() != "Constant" || !n.domain().empty() || !value || !value->has_t()) {
        return std::nullopt;
      }
      return value->t();
    });
  }

  int IdentityOfConstants() {
    return NodesToInitializers([&](const NodeProto& n) -> std::optional<TensorProto> {
      if (n.op_type() != "Identity" || n.input_size() != 1 || !initializers_.count(n.input(0))) {
        return std::nullopt;
      }
      return *initializers_.at(n.input(0));
    });
  }

  // One folding pass with fresh shapes; returns the nodes folded.
  int FoldOnce() {
    const auto shapes = InferStaticShapes(model_);
    std::unordered_map<std::string, Const> values;
    auto constant = [&](const std::string& name) -> const Const* {
      if (auto it = values.find(name); it != values.end()) return &it->second;
      auto init = initializers_.find(name);
      if (init == initializers_.end()) return nullptr;
      Const c;
      if (!ReadTensor(*init->second, &c)) return nullptr;
      return &values.emplace(name, std::move(c)).first->second;
    };
    return NodesToInitializers([&](const NodeProto& n) -> std::optional<TensorProto> {
      if (!n.domain().empty()) return std::nullopt;
      std::optional<Const> folded;
      if (n.op_type() == "Shape" && n.input_size() == 1) {
        auto it = shapes.find(n.input(0));
        if (it != shapes.end() && IsStatic(it->second)) {
          const std::int64_t rank = it->second.size();
          std::int64_t start = IntAttribute(n, "start", 0), end = IntAttribute(n, "end", rank);
          if (start < 0) start += rank;
          if (end < 0) end += rank;
          start = std::clamp<std::int64_t>(start, 0, rank);
          end = std::clamp<std::int64_t>(end, start, rank);
          Const c;
          c.type = TensorProto::INT64;
          c.shape = {end - start};
          for (std::int64_t d = start; d < end; ++d) c.v.push_back(it->second[d]);
          folded = c;
        }
      } else if (kFoldedOps.count(n.op_type()) && n.input_size() > 0) {
        std::vector<const Const*> in;
        bool all = true;
        for (const std::string& name : n.input()) {
          if (name.empty()) {
            in.push_back(nullptr);
            continue;
          }
          const Const* c = constant(name);
          if (!c) {
            all = false;
            break;
          }
          in.push_back(c);
        }
        while (!in.empty() && !in.back()) in.pop_back();
        if (all && !in.empty() && in[0]) {
          try {
            folded = Evaluate(n, in);
          } catch (const std::exception&) {
            folded.reset();  // out-of-range axis and the like: left to the runtime
          }
        }
      }
      if (!folded) return std::nullopt;
      TensorProto t = WriteTensor(*folded, n.output(0));
      values[n.output(0)] = std::move(*folded);  // later nodes fold on it
      return t;
    });
  }

  int SplitSizesToAttribute() {
    int count = 0;
    for (NodeProto& n : *g_->mutable_node()) {
      if (n.op_type() != "Split" || n.input_size() != 2 || !initializers_.count(n.input(1))) {
        continue;
      }
      Const sizes;
      if (!ReadTensor(*initializers_.at(n.input(1)), &sizes)) continue;
      AttributeProto* a = n.add_attribute();
      a->set_name("split");
      a->set_type(AttributeProto::INTS);
      for (double s : sizes.v) a->add_ints(static_cast<std::int64_t>(s));
      n.mutable_input()->RemoveLast();
      ++count;
    }
    return count;
  }

  int ExpandBroadcastConstants() {
    const auto shapes = InferStaticShapes(model_);
    int count = 0;
    for (NodeProto& n : *g_->mutable_node()) {
      const std::string& op = n.op_type();
      if ((op != "Add" && op != "Sub" && op != "Mul" && op != "Div") || n.input_size() != 2) {
        continue;
      }
      auto out = shapes.find(n.output(0));
      if (out == shapes.end() || !IsStatic(out->second)) continue;
      const std::vector<std::int64_t>& shape = out->second;
      for (int k = 0; k < 2; ++k) {
        auto init = initializers_.find(n.input(k));
        if (init == initializers_.end()) continue;
        Const c;
        if (!ReadTensor(*init->second, &c) || c.Size() <= 1) continue;
        std::vector<std::int64_t> padded(shape.size(), 1);
        if (c.shape.size() > shape.size()) continue;
        std::copy(c.shape.begin(), c.shape.end(), padded.begin() + (shape.size() - c.shape.size()));
        if (padded == shape) continue;
        bool per_channel = shape.size() >= 2;
        for (std::size_t d = 0; d < shape.size() && per_channel; ++d) {
          per_channel = d == 1 ? padded[d] == shape[d] : padded[d] == 1;
        }
        if (per_channel) continue;
        if (Broadcast(c.shape, shape) != shape) continue;
        const std::string name = n.input(k) + "/expanded_to/" + n.output(0);
        *g_->add_initializer() = WriteTensor(BroadcastTo(c, shape), name);
        n.set_input(k, name);
        ++count;
      }
    }
    ReadInitializers();
    return count;
  }

  int SafeAttention() {
    std::unordered_map<std::string, int> uses;
    std::unordered_map<std::string, const NodeProto*> producer;
    for (const NodeProto& n : g_->node()) {
      for (const std::string& i : n.input()) ++uses[i];
      for (const std::string& o : n.output()) producer[o] = &n;
    }
    // MatMul output -> (the Mul's output, the scalar).
    std::unordered_map<std::string, std::pair<std::string, std::string>> scaled;
    std::unordered_set<const NodeProto*> absorbed;
    for (const NodeProto& n : g_->node()) {
      if (n.op_type() != "Mul" || n.input_size() != 2) continue;
      for (int k = 0; k < 2; ++k) {
        const std::string& product = n.input(k);
        const std::string& scalar = n.input(1 - k);
        auto p = producer.find(product);
        auto init = initializers_.find(scalar);
        if (p == producer.end() || p->second->op_type() != "MatMul" ||
            init == initializers_.end() || uses[product] != 1 || graph_outputs_.count(product)) {
          continue;
        }
        Const c;
        if (!ReadTensor(*init->second, &c) || c.Size() != 1 || c.type != TensorProto::FLOAT) {
          continue;
        }
        scaled[product] = {n.output(0), scalar};
        absorbed.insert(&n);
        break;
      }
    }
    if (scaled.empty()) return 0;
    std::vector<NodeProto> nodes;
    for (const NodeProto& n : g_->node()) {
      if (absorbed.count(&n)) continue;
      auto s = n.op_type() == "MatMul" ? scaled.find(n.output(0)) : scaled.end();
      if (s == scaled.end()) {
        nodes.push_back(n);
        continue;
      }
      NodeProto pre;
      pre.set_op_type("Mul");
      pre.set_name(n.name() + "/prescale");
      pre.add_input(n.input(0));
      pre.add_input(s->second.second);
      pre.add_output(n.output(0) + "/prescaled_input");  // unique: the MatMul's output is
      NodeProto product = n;
      product.set_input(0, pre.output(0));
      product.set_output(0, s->second.first);
      nodes.push_back(pre);
      nodes.push_back(product);
    }
    SetNodes(nodes);
    return static_cast<int>(scaled.size());
  }

  int DropUnusedInitializers() {
    std::unordered_set<std::string> used(graph_outputs_.begin(), graph_outputs_.end());
    // Every node's inputs, those of subgraphs (If, Loop, Scan bodies) too.
    std::function<void(const GraphProto&)> collect = [&](const GraphProto& graph) {
      for (const NodeProto& n : graph.node()) {
        used.insert(n.input().begin(), n.input().end());
        for (const AttributeProto& a : n.attribute()) {
          if (a.has_g()) collect(a.g());
          for (const GraphProto& sub : a.graphs()) collect(sub);
        }
      }
    };
    collect(*g_);
    std::unordered_set<std::string> dropped_names;
    std::vector<TensorProto> keep;
    int dropped = 0;
    for (const TensorProto& t : g_->initializer()) {
      if (used.count(t.name())) {
        keep.push_back(t);
      } else {
        dropped_names.insert(t.name());
        ++dropped;
      }
    }
    g_->clear_initializer();
    for (TensorProto& t : keep) *g_->add_initializer() = std::move(t);
    // Graph inputs that named a dropped initializer (IR < 4 lists them) go too.
    std::vector<onnx::ValueInfoProto> inputs;
    for (const auto& vi : g_->input()) {
      if (!dropped_names.count(vi.name())) inputs.push_back(vi);
    }
    g_->clear_input();
    for (auto& vi : inputs) *g_->add_input() = std::move(vi);
    ReadInitializers();
    return dropped;
  }

 private:
  void ReadInitializers() {
    initializers_.clear();
    for (const TensorProto& t : g_->initializer()) initializers_[t.name()] = &t;
  }
  // Every single-output node (not a graph output) for which `constant_of` gives a tensor is
  // replaced by that tensor, an initializer named after the node's output; returns how many.
  template <typename F>
  int NodesToInitializers(F constant_of) {
    int count = 0;
    std::vector<NodeProto> keep;
    for (const NodeProto& n : g_->node()) {
      std::optional<TensorProto> t;
      if (n.output_size() == 1 && !graph_outputs_.count(n.output(0))) t = constant_of(n);
      if (t) {
        t->set_name(n.output(0));
        *g_->add_initializer() = std::move(*t);
        ++count;
      } else {
        keep.push_back(n);
      }
    }
    SetNodes(keep);
    ReadInitializers();
    return count;
  }
  void SetNodes(const std::vector<NodeProto>& nodes) {
    g_->clear_node();
    for (const NodeProto& n : nodes) *g_->add_node() = n;
  }

  ModelProto* model_;
  GraphProto* g_;
  std::unordered_set<std::string> graph_outputs_;
  std::unordered_map<std::string, const TensorProto*> initializers_;
};

ModelProto ReadModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("cannot open the ONNX model '" + path + "'");
  ModelProto model;
  if (!model.ParseFromIstream(&in)) {
    throw std::invalid_argument("'" + path + "' is not an ONNX model (protobuf parse failed)");
  }
  if (!model.has_graph() || model.graph().node_size() == 0) {
    throw std::invalid_argument("'" + path + "': the ONNX model has no graph");
  }
  return model;
}

UltralyticsMetadata MetadataOf(const ModelProto& model, const std::string& path) {
  std::map<std::string, std::string> properties;
  for (const auto& p : model.metadata_props()) properties[p.key()] = p.value();
  try {
    return ParseUltralyticsMetadata(properties);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("'" + path + "': " + e.what());
  }
}

std::vector<std::int64_t> ShapeOf(const onnx::ValueInfoProto& vi) {
  std::vector<std::int64_t> s;
  if (!vi.type().has_tensor_type()) return s;
  for (const auto& d : vi.type().tensor_type().shape().dim()) {
    s.push_back(d.has_dim_value() ? d.dim_value() : -1);
  }
  return s;
}

}  // namespace

UltralyticsMetadata ParseUltralyticsMetadata(
    const std::map<std::string, std::string>& properties) {
  UltralyticsMetadata m;
  m.properties = properties;
  auto get = [&](const std::string& key) -> const std::string* {
    auto it = properties.find(key);
    return it == properties.end() ? nullptr : &it->second;
  };
  if (const std::string* v = get("author")) m.author = *v;
  if (const std::string* v = get("version")) m.version = *v;
  if (const std::string* v = get("task")) m.task = *v;
  if (const std::string* v = get("stride")) {
    const auto values = LiteralParser("stride", *v).IntList();
    m.stride = PositiveInt("stride", *std::max_element(values.begin(), values.end()));
  }
  if (const std::string* v = get("imgsz")) {
    const auto values = LiteralParser("imgsz", *v).IntList();
    if (values.size() > 2) {
      throw std::invalid_argument("metadata 'imgsz': \"" + *v + "\" is not [height, width]");
    }
    m.input_height = PositiveInt("imgsz", values.front());
    m.input_width = PositiveInt("imgsz", values.back());
  }
  if (const std::string* v = get("kpt_shape")) {
    const auto values = LiteralParser("kpt_shape", *v).IntList();
    if (values.size() != 2) {
      throw std::invalid_argument("metadata 'kpt_shape': \"" + *v + "\" is not [keypoints, dims]");
    }
    m.num_keypoints = PositiveInt("kpt_shape", values[0]);
    m.keypoint_dims = PositiveInt("kpt_shape", values[1]);
  }
  if (const std::string* v = get("names")) m.names = LiteralParser("names", *v).IndexedNames();
  return m;
}

UltralyticsMetadata ReadOnnxMetadata(const std::string& path) {
  return MetadataOf(ReadModel(path), path);
}

OnnxImport ImportOnnxModel(const std::string& path, const OnnxImportOptions& options) {
  ModelProto model = ReadModel(path);
  OnnxImport out;
  out.path = path;
  out.metadata = MetadataOf(model, path);
  out.ir_version = model.ir_version();
  for (const auto& o : model.opset_import()) {
    if (o.domain().empty() || o.domain() == "ai.onnx") out.opset = o.version();
  }
  out.producer = model.producer_name() + " " + model.producer_version();
  const GraphProto& g = model.graph();
  std::unordered_set<std::string> initializer_names;
  for (const auto& t : g.initializer()) initializer_names.insert(t.name());
  for (const auto& vi : g.input()) {
    if (initializer_names.count(vi.name())) continue;
    out.input_name = vi.name();
    out.input_shape = ShapeOf(vi);
    break;
  }
  if (g.output_size() > 0) {
    out.output_name = g.output(0).name();
    out.output_shape = ShapeOf(g.output(0));
  }
  out.nodes_before = g.node_size();
  if (options.rewrite) {
    GraphRewriter rw(&model);
    auto note = [&](const std::string& what, int count) {
      if (count > 0) out.changes.push_back(what + ": " + std::to_string(count));
    };
    note("Constant nodes made initializers", rw.ConstantsToInitializers());
    note("Identity nodes of constants materialised", rw.IdentityOfConstants());
    int folded = 0;
    for (int pass = 0; pass < 16; ++pass) {
      const int n = rw.FoldOnce();
      if (n == 0) break;
      folded += n;
    }
    note("nodes folded to constants (Shape chains)", folded);
    note("constants expanded to their broadcast shape", rw.ExpandBroadcastConstants());
    // After the expansion: the attribute form is not valid ONNX at opset >= 13, so shape
    // inference stops at it.
    note("Split sizes moved to the 'split' attribute", rw.SplitSizesToAttribute());
    if (options.safe_attention) {
      note("attention products rewritten (q^T @ k) * s -> (q^T * s) @ k", rw.SafeAttention());
    }
    note("unused initializers dropped", rw.DropUnusedInitializers());
    model.mutable_graph()->clear_value_info();
  }
  out.nodes_after = model.graph().node_size();
  if (!model.SerializeToString(&out.bytes)) {
    throw std::invalid_argument("'" + path + "': the rewritten model does not serialise");
  }
  return out;
}

}  // namespace sparksim
