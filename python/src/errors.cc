#include "errors.h"

#include <exception>
#include <string>

#include "sparksim/core/error.h"
#include "sparksim/geometry/option_error.h"

namespace sparksim::python {
namespace {

namespace py = pybind11;

PyObject* error_type = nullptr;  // sparksim.Error, alive as long as the module

// Raises sparksim.Error(message) with its attributes set.
void Raise(const char* message, const std::string& file, int line, const std::string& key) {
  py::object error = py::reinterpret_borrow<py::object>(error_type)(message);
  error.attr("file") = file;
  error.attr("line") = line;
  error.attr("key") = key;
  PyErr_SetObject(error_type, error.ptr());
}

// An option's keyword argument: the field's name without its struct ("render.edge_spp" is
// the keyword edge_spp).
std::string KeywordOf(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

}  // namespace

void RegisterErrors(py::module_& m) {
  error_type = PyErr_NewExceptionWithDoc(
      "sparksim.Error",
      "Bad input or an output that cannot be written: the message names the file, line and "
      "key, also given as the attributes file, line and key.",
      PyExc_ValueError, nullptr);
  m.attr("Error") = py::handle(error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      Raise(e.what(), e.file(), e.line(), e.key());
    } catch (const OutputError& e) {
      Raise(e.what(), e.path(), 0, "");
    } catch (const OptionError& e) {
      Raise(e.what(), "", 0, KeywordOf(e.key()));
    }
  });
}

}  // namespace sparksim::python
