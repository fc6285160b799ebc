// tec._tec: the compiled half of the Python package tec (python/tec/__init__.py is the
// public face). tec's errors become Python exceptions of the same hierarchy:
//   tec.Error (Exception)                      <- tec::Error
//   tec.InvalidArgument (tec.Error, ValueError) <- tec::InvalidArgument
//   tec.RuntimeError (tec.Error, RuntimeError)  <- tec::RuntimeError
//   tec.ParseError, tec.NumericalError (tec.RuntimeError)
// so `except ValueError` / `except RuntimeError` catch them as well as `except tec.Error`.

#include "common.hpp"

#include <tec/core/version.hpp>

#include <Python.h>

namespace tecpy {
namespace {

PyObject* new_exception(py::module_& m, const char* name, py::tuple bases, const char* doc) {
  const std::string full = std::string("tec.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(full.c_str(), doc, bases.ptr(), nullptr);
  if (!type) throw py::error_already_set();
  m.add_object(name, py::handle(type));  // add_object takes its own reference
  return type;
}

}  // namespace
}  // namespace tecpy

PYBIND11_MODULE(_tec, m) {
  using namespace tecpy;
  m.doc() = "tec's compiled core (use the package tec)";
  py::handle exc_base(PyExc_Exception), value_error(PyExc_ValueError), runtime_error(PyExc_RuntimeError);
  static PyObject* error = new_exception(m, "Error", py::make_tuple(exc_base), "Base of every error tec raises.");
  static PyObject* invalid_argument =
      new_exception(m, "InvalidArgument", py::make_tuple(py::handle(error), value_error),
                    "A parameter outside its documented domain (the message names it and its value).");
  static PyObject* runtime = new_exception(m, "RuntimeError", py::make_tuple(py::handle(error), runtime_error),
                                           "Data, file or environment errors.");
  static PyObject* parse_error = new_exception(m, "ParseError", py::make_tuple(py::handle(runtime)),
                                               "A file that does not parse (the message names the file and place).");
  static PyObject* numerical_error = new_exception(m, "NumericalError", py::make_tuple(py::handle(runtime)),
                                                   "A solver or factorisation failure.");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const tec::InvalidArgument& e) {
      PyErr_SetString(invalid_argument, e.what());
    } catch (const tec::ParseError& e) {
      PyErr_SetString(parse_error, e.what());
    } catch (const tec::NumericalError& e) {
      PyErr_SetString(numerical_error, e.what());
    } catch (const tec::RuntimeError& e) {
      PyErr_SetString(runtime, e.what());
    }
  });
  m.attr("__version__") = tec::version_string;
  init_cloud(m);
  init_laplacian(m);
  init_eigenbasis(m);
  init_explorer(m);
}
