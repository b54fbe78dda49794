#include "python_compensator.hpp"

#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <optional>

#include "shakearray/core/config.hpp"

namespace shakearray::python {

namespace {

// The exception of the compensator that failed on this thread, kept while an ErrorScope waits.
struct PendingError {
  int scopes = 0;
  std::exception_ptr error;
};
thread_local PendingError pending;

}  // namespace

ErrorScope::ErrorScope() {
  ++pending.scopes;
  pending.error = nullptr;
}

ErrorScope::~ErrorScope() {
  if (--pending.scopes == 0 && pending.error) {
    py::gil_scoped_acquire gil;  // the kept exception holds Python objects
    pending.error = nullptr;
  }
}

void ErrorScope::rethrow() {
  if (!pending.error) return;
  std::exception_ptr e = pending.error;
  pending.error = nullptr;
  std::rethrow_exception(e);
}

void bind_signals(py::module_& m) {
  py::class_<Signals>(m, "Signals",
                      "What a Python compensator's step() reads at one tick (one object, updated in place every "
                      "tick: copy what you keep).")
      .def_readonly("n_tables", &Signals::n_tables)
      .def_readonly("t_s", &Signals::t_s, "time of this tick [s]")
      .def_readonly("dt_s", &Signals::dt_s, "controller period [s]")
      .def_readonly("values", &Signals::values, "n_tables x len(SIGNALS) array, columns in SIGNALS order")
      .def(
          "__getitem__",
          [](const Signals& s, const std::string& name) {
            const auto k = static_cast<py::ssize_t>(parse_loop_signal(name));
            return py::array_t<double>({static_cast<py::ssize_t>(s.n_tables)},
                                       {static_cast<py::ssize_t>(sizeof(double) * kLoopSignalsPerTable)},
                                       s.values.data() + k, s.values);
          },
          "one signal of every table, by name ('measured_acceleration')")
      .def("__repr__", [](const Signals& s) {
        return "<shakearray.Signals t=" + std::to_string(s.t_s) + " s, " + std::to_string(s.n_tables) + " tables>";
      });
}

PythonCompensator::PythonCompensator(py::object instance, int n_tables, std::string fallback_name)
    : n_tables_(n_tables) {
  py::gil_scoped_acquire gil;
  try {
    init(std::move(instance), std::move(fallback_name));
  } catch (...) {
    release();  // with the lock held: the members would be released without it
    throw;
  }
}

void PythonCompensator::init(py::object instance, std::string fallback_name) {
  instance_ = std::move(instance);
  if (!py::hasattr(instance_, "step"))
    throw std::invalid_argument("a Python compensator needs a step(signals) method; " +
                                py::str(py::repr(instance_)).cast<std::string>() + " has none");
  step_ = instance_.attr("step");
  if (py::hasattr(instance_, "reset")) reset_ = instance_.attr("reset");
  name_ = py::hasattr(instance_, "name") ? py::str(instance_.attr("name")).cast<std::string>() : fallback_name;
  if (py::hasattr(instance_, "required_signals"))
    for (const py::handle h : instance_.attr("required_signals")) {
      const auto s = py::str(h).cast<std::string>();
      (void)parse_loop_signal(s);  // an unknown name is refused here
      required_.push_back(s);
    }
  auto signals = std::make_unique<Signals>();
  signals->n_tables = n_tables_;
  signals->values = py::array_t<double>({static_cast<py::ssize_t>(n_tables_), py::ssize_t{kLoopSignalsPerTable}});
  signals_ = signals.get();
  signals_handle_ = py::cast(std::move(signals), py::return_value_policy::take_ownership);
}

PythonCompensator::~PythonCompensator() {
  py::gil_scoped_acquire gil;
  release();
}

void PythonCompensator::release() noexcept {
  signals_handle_ = py::object();
  reset_ = py::object();
  step_ = py::object();
  instance_ = py::object();
}

void PythonCompensator::fail(const char* where, double t_s) noexcept {
  failed_ = true;
  try {
    throw;  // the Python exception being handled
  } catch (py::error_already_set& e) {
    try {
      const std::string note =
          "in compensator '" + name_ + "' " + where + " at t = " + std::to_string(t_s) + " s (the run stopped there)";
      if (py::hasattr(e.value(), "add_note")) e.value().attr("add_note")(note);
      if (pending.scopes > 0) {
        pending.error = std::current_exception();
      } else if (e.matches(PyExc_KeyboardInterrupt)) {
        // Ctrl-C landed in step() (it runs in the main thread, where Python handles
        // signals): handed on to whoever looks for it next (tune's, bench's cancel).
        PyErr_SetInterrupt();
      } else {
        PySys_WriteStderr("shakearray: error: %s: %s\n", note.c_str(), e.what());
      }
    } catch (...) {
    }
  } catch (...) {
    if (pending.scopes > 0) pending.error = std::current_exception();
  }
}

void PythonCompensator::reset() noexcept {
  failed_ = false;
  if (!reset_) return;
  py::gil_scoped_acquire gil;
  try {
    reset_();
  } catch (...) {
    fail("reset()", 0.0);
  }
}

void PythonCompensator::step(const LoopSignals& in, std::span<double> out) noexcept {
  if (failed_) {
    for (double& d : out) d = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  py::gil_scoped_acquire gil;
  try {
    signals_->t_s = in.t_s;
    signals_->dt_s = in.dt_s;
    double* v = signals_->values.mutable_data();
    std::copy(in.values.begin(), in.values.end(), v);
    const py::object r = step_(signals_handle_);
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
    if (!a || a.size() != static_cast<py::ssize_t>(out.size())) {
      // A Python exception, as one raised in step() itself
      if (!a)
        PyErr_SetString(PyExc_TypeError, "step() must return one number per table");
      else
        PyErr_SetString(PyExc_ValueError, ("step() returned " + std::to_string(a.size()) + " corrections for " +
                                           std::to_string(out.size()) + " tables")
                                              .c_str());
      throw py::error_already_set();
    }
    std::copy(a.data(), a.data() + a.size(), out.begin());
  } catch (...) {
    fail("step()", in.t_s);
    for (double& d : out) d = std::numeric_limits<double>::quiet_NaN();
  }
}

py::object from_json(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

std::unique_ptr<PythonCompensator> configured_compensator(py::object instance, const CompensatorContext& ctx,
                                                          std::string fallback_name) {
  const int n = ctx.model ? ctx.model->n_tables() : 1;
  if (py::hasattr(instance, "configure")) {
    py::dict d;
    d["sample_rate_hz"] = ctx.sample_rate_hz;
    d["dt_s"] = 1.0 / ctx.sample_rate_hz;
    d["n_tables"] = n;
    d["delay_samples"] = ctx.delay_samples;
    d["measured"] = ctx.measured;
    if (ctx.model) d["model"] = from_json(to_json(*ctx.model));
    instance.attr("configure")(d);
  }
  return std::make_unique<PythonCompensator>(std::move(instance), n, std::move(fallback_name));
}

ParamValue param_value(const std::string& name, const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (PyIndex_Check(v.ptr()) || py::hasattr(v, "__float__"))  // numpy's scalars too
    return py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>();
  throw std::invalid_argument("compensator parameter '" + name + "' = " + py::str(py::repr(v)).cast<std::string>() +
                              " must be a number, a string or a flag");
}

py::object to_python(const ParamValue& v) {
  if (const auto* d = std::get_if<double>(&v)) return py::float_(*d);
  if (const auto* s = std::get_if<std::string>(&v)) return py::str(*s);
  if (const auto* b = std::get_if<bool>(&v)) return py::bool_(*b);
  if (const auto* n = std::get_if<std::vector<double>>(&v)) return py::cast(*n);
  return py::cast(std::get<std::vector<std::string>>(v));
}

CompensatorEntry python_entry(py::object cls, std::string name, std::string summary, ParamMap params) {
  // The class lives as long as the registry, which outlives the interpreter: it is kept
  // here on purpose, never released (releasing it after the interpreter ends would crash).
  auto* kept = new py::object(std::move(cls));
  CompensatorEntry e;
  e.name = name;
  e.summary = std::move(summary);
  for (const auto& [pname, value] : params) e.params.push_back(ParamSpec{pname, "", "", value, Range{}, {}});
  e.resolve = [params, name](const ParamMap& given, double) {
    ParamMap all = params;
    for (const auto& [pname, value] : given) {
      const auto it = params.find(pname);
      if (it == params.end()) {
        std::vector<std::string> known;
        for (const auto& kv : params) known.push_back(kv.first);
        detail::unknown_parameter("compensator '" + name + "'", pname, known);
      }
      if (value.index() != it->second.index())
        detail::wrong_type("compensator", pname, value,
                           std::holds_alternative<double>(it->second) ? "a number"
                           : std::holds_alternative<bool>(it->second) ? "true or false"
                                                                       : "a string");
      all[pname] = value;
    }
    return all;
  };
  e.make = [kept, name, resolve = e.resolve](const ParamMap& given,
                                             const CompensatorContext& ctx) -> std::unique_ptr<Compensator> {
    const ParamMap all = resolve(given, ctx.sample_rate_hz);
    py::gil_scoped_acquire gil;
    py::dict kwargs;
    for (const auto& [pname, value] : all) kwargs[py::str(pname)] = to_python(value);
    try {
      return configured_compensator((*kept)(**kwargs), ctx, name);
    } catch (py::error_already_set& err) {
      throw std::invalid_argument("compensator '" + name + "': " + std::string(err.what()));
    }
  };
  return e;
}

}  // namespace shakearray::python
