// sparksim's errors as Python exceptions: InputError (bad input: a YAML key, a value),
// OutputError (a file that cannot be written) and OptionError (an options struct's Check())
// raise `sparksim.Error`, a subclass of ValueError with the attributes `file`, `line` and `key`
// (file "" and line 0 when unknown; for an option, key is the keyword argument's name).
#pragma once

#include <pybind11/pybind11.h>

namespace sparksim::python {

// Adds sparksim.Error to `m` and translates the C++ errors into it.
void RegisterErrors(pybind11::module_& m);

}  // namespace sparksim::python
