// The one file that knows about Python: binds the C++ core as the private module shoal._core.
//
// Arrays cross the boundary as float32 (Blender's own float), C-contiguous, with their shapes
// checked here; a wrong shape or dtype is a ValueError that names the argument and both
// shapes. std::invalid_argument from the core becomes ValueError. The GIL is released around
// the pure C++ loops only.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "params.h"
#include "school.h"
#include "swim_wave.h"

namespace py = pybind11;
using shoal::BoundaryShape;
using shoal::School;
using shoal::SchoolParams;

namespace {

using FloatArray = py::array_t<float, py::array::c_style>;

std::string shape_text(const std::vector<py::ssize_t>& shape) {
  std::ostringstream s;
  s << "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  s << (shape.size() == 1 ? ",)" : ")");
  return s.str();
}

// Checks that `value` is a float32 C-contiguous array of exactly `shape`; returns it typed.
FloatArray checked_array(const char* name, const py::handle& value, const std::vector<py::ssize_t>& shape) {
  if (!py::isinstance<py::array>(value)) {
    throw py::value_error(std::string(name) + " must be a numpy array of shape " + shape_text(shape) +
                          ", got " + std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  const py::array array = py::reinterpret_borrow<py::array>(value);
  std::vector<py::ssize_t> got(array.shape(), array.shape() + array.ndim());
  if (got != shape) {
    throw py::value_error(std::string(name) + " must have shape " + shape_text(shape) + ", got " + shape_text(got));
  }
  if (!array.dtype().is(py::dtype::of<float>())) {
    throw py::value_error(std::string(name) + " must have dtype float32, got " + std::string(py::str(array.dtype())));
  }
  if (!(array.flags() & py::array::c_style)) {
    throw py::value_error(std::string(name) + " must be C-contiguous");
  }
  return py::reinterpret_borrow<FloatArray>(array);
}

FloatArray new_array(const std::vector<py::ssize_t>& shape) { return FloatArray(shape); }

// --- SchoolParams -----------------------------------------------------------------------

const char* boundary_name(BoundaryShape b) {
  switch (b) {
    case BoundaryShape::kBox: return "box";
    case BoundaryShape::kSphere: return "sphere";
    default: return "none";
  }
}

BoundaryShape boundary_from_name(const std::string& name) {
  if (name == "none") return BoundaryShape::kNone;
  if (name == "box") return BoundaryShape::kBox;
  if (name == "sphere") return BoundaryShape::kSphere;
  throw py::value_error("boundary must be one of 'none', 'box', 'sphere', got '" + name + "'");
}

void set_vector(const char* name, double* out, const py::handle& value) {
  std::vector<double> v;
  try {
    v = py::cast<std::vector<double>>(value);
  } catch (const py::cast_error&) {
    throw py::value_error(std::string(name) + " must be 3 numbers (m), got " + std::string(py::repr(value)));
  }
  if (v.size() != 3) {
    throw py::value_error(std::string(name) + " must be 3 numbers (m), got " + std::to_string(v.size()));
  }
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(v[a])) throw py::value_error(std::string(name) + " must be finite, got " + std::string(py::repr(value)));
    if (std::string(name) == "boundary_size" && v[a] <= 0.0) {
      throw py::value_error("boundary_size must be positive (m), got " + std::string(py::repr(value)));
    }
  }
  for (int a = 0; a < 3; ++a) out[a] = v[a];
}

double scalar_from_python(const shoal::ParamInfo& info, const py::handle& value) {
  // bool is an int in Python, but count=True is a mistake, not a count.
  if (py::isinstance<py::bool_>(value) || !py::hasattr(value, "__float__")) {
    throw py::value_error(std::string(info.name) + " must be a number, got " + std::string(py::repr(value)));
  }
  const double d = py::cast<double>(py::float_(py::reinterpret_borrow<py::object>(value)));
  // Whole-number parameters also reject 2.5; the range check (core) rejects NaN and infinity.
  if (std::string(info.type) != "real" && std::isfinite(d) && d != std::floor(d)) {
    throw py::value_error(std::string(info.name) + " must be a whole number, got " + std::string(py::repr(value)));
  }
  return d;
}

void set_field(SchoolParams& p, const std::string& name, const py::handle& value) {
  if (name == "boundary") {
    if (!py::isinstance<py::str>(value)) throw py::value_error("boundary must be one of 'none', 'box', 'sphere'");
    p.boundary = boundary_from_name(py::cast<std::string>(value));
    return;
  }
  if (name == "boundary_center") return set_vector("boundary_center", p.boundary_center, value);
  if (name == "boundary_size") return set_vector("boundary_size", p.boundary_size, value);
  for (const shoal::ParamInfo& info : shoal::param_table()) {
    if (name == info.name) {
      shoal::set_param(&p, name, scalar_from_python(info, value));
      return;
    }
  }
  throw py::type_error("SchoolParams has no parameter '" + name + "'");
}

py::object get_field(const SchoolParams& p, const shoal::ParamInfo& info) {
  double v = 0.0;
  shoal::get_param(p, info.name, &v);
  if (std::string(info.type) == "real") return py::float_(v);
  return py::int_(static_cast<long long>(v));
}

py::dict params_to_dict(const SchoolParams& p) {
  py::dict d;
  for (const shoal::ParamInfo& info : shoal::param_table()) d[info.name] = get_field(p, info);
  d["boundary"] = boundary_name(p.boundary);
  d["boundary_center"] = py::make_tuple(p.boundary_center[0], p.boundary_center[1], p.boundary_center[2]);
  d["boundary_size"] = py::make_tuple(p.boundary_size[0], p.boundary_size[1], p.boundary_size[2]);
  return d;
}

SchoolParams params_from_kwargs(const py::kwargs& kwargs) {
  SchoolParams p;
  for (const auto& item : kwargs) set_field(p, py::cast<std::string>(item.first), item.second);
  return p;
}

py::list field_table() {
  py::list rows;
  for (const shoal::ParamInfo& info : shoal::param_table()) {
    py::dict row;
    row["name"] = info.name;
    row["type"] = info.type;
    row["default"] = std::string(info.type) == "real" ? py::object(py::float_(info.default_value))
                                                        : py::object(py::int_(static_cast<long long>(info.default_value)));
    row["min"] = info.min;
    row["max"] = info.max;
    row["unit"] = info.unit;
    row["doc"] = info.doc;
    rows.append(row);
  }
  return rows;
}

void bind_params(py::module_& m) {
  py::class_<SchoolParams> cls(m, "SchoolParams", R"doc(
Every coefficient of the school model, with defaults. Keyword arguments set fields by name;
SchoolParams.fields() lists each one's unit, default, range and meaning. Out-of-range, NaN or
infinite values raise ValueError naming the parameter and its allowed range.)doc");
  cls.def(py::init(&params_from_kwargs));
  for (const shoal::ParamInfo& info : shoal::param_table()) {
    const std::string name = info.name;
    const shoal::ParamInfo row = info;
    const std::string doc = std::string(info.doc) + (info.unit[0] ? std::string(" [") + info.unit + "]" : std::string());
    cls.def_property(
        info.name, [row](const SchoolParams& p) { return get_field(p, row); },
        [name](SchoolParams& p, const py::object& v) { set_field(p, name, v); }, doc.c_str());
  }
  cls.def_property(
      "boundary", [](const SchoolParams& p) { return std::string(boundary_name(p.boundary)); },
      [](SchoolParams& p, const py::object& v) { set_field(p, "boundary", v); },
      "container the school is kept in: 'none', 'box' or 'sphere'");
  cls.def_property(
      "boundary_center", [](const SchoolParams& p) { return py::make_tuple(p.boundary_center[0], p.boundary_center[1], p.boundary_center[2]); },
      [](SchoolParams& p, const py::object& v) { set_field(p, "boundary_center", v); }, "container centre [m]");
  cls.def_property(
      "boundary_size", [](const SchoolParams& p) { return py::make_tuple(p.boundary_size[0], p.boundary_size[1], p.boundary_size[2]); },
      [](SchoolParams& p, const py::object& v) { set_field(p, "boundary_size", v); },
      "box half-extents, or the sphere's radius as the first number [m]");
  cls.def_static("fields", &field_table, "Each scalar parameter: name, type, default, min, max, unit, doc.");
  cls.def("to_dict", &params_to_dict, "Every parameter by name.");
  cls.def("validate", [](const SchoolParams& p) { shoal::validate(p); },
          "Raises ValueError if any parameter, or a pair of them, is inconsistent.");
  cls.def("replace", [](const SchoolParams& p, const py::kwargs& kw) {
    SchoolParams q = p;
    for (const auto& item : kw) set_field(q, py::cast<std::string>(item.first), item.second);
    return q;
  }, "A copy with the given fields changed.");
  cls.def("__eq__", [](const SchoolParams& a, const SchoolParams& b) {
    return params_to_dict(a).equal(params_to_dict(b));
  });
  cls.def("__repr__", [](const SchoolParams& p) {
    const SchoolParams defaults;
    const py::dict mine = params_to_dict(p);
    const py::dict base = params_to_dict(defaults);
    std::string out = "SchoolParams(";
    bool first = true;
    for (const auto& item : mine) {
      const py::object default_value = base[item.first];
      if (default_value.equal(py::reinterpret_borrow<py::object>(item.second))) continue;
      out += (first ? "" : ", ") + py::cast<std::string>(item.first) + "=" + std::string(py::repr(item.second));
      first = false;
    }
    return out + ")";
  });
  cls.def(py::pickle([](const SchoolParams& p) { return params_to_dict(p); },
                     [](const py::dict& d) {
                       SchoolParams p;
                       for (const auto& item : d) set_field(p, py::cast<std::string>(item.first), item.second);
                       return p;
                     }));
}

// --- School -----------------------------------------------------------------------------

template <class Write>
FloatArray read(const School& s, std::vector<py::ssize_t> shape, Write write) {
  FloatArray out = new_array(shape);
  float* data = out.mutable_data();
  {
    py::gil_scoped_release release;
    write(s, data);
  }
  return out;
}

py::ssize_t fish(const School& s) { return s.count(); }

py::dict steering_dict(const School& s) {
  const shoal::SteeringBreakdown b = s.steering();
  const py::ssize_t n = s.count();
  FloatArray collision({n, py::ssize_t(3)}), boundary({n, py::ssize_t(3)}), alignment({n, py::ssize_t(3)}),
      schooling({n, py::ssize_t(3)}), allocated({n, py::ssize_t(3)});
  py::array_t<int> neighbours(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      collision.mutable_at(i, a) = b.requests[i].collision[a];
      boundary.mutable_at(i, a) = b.requests[i].boundary[a];
      alignment.mutable_at(i, a) = b.requests[i].alignment[a];
      schooling.mutable_at(i, a) = b.requests[i].schooling[a];
      allocated.mutable_at(i, a) = b.allocated[i][a];
    }
    neighbours.mutable_at(i) = b.requests[i].neighbours;
  }
  py::dict d;
  d["collision"] = collision;
  d["boundary"] = boundary;
  d["alignment"] = alignment;
  d["schooling"] = schooling;
  d["allocated"] = allocated;
  d["neighbours"] = neighbours;
  return d;
}

// Runs `frames` frames at `fps` after `warmup` seconds, recording every frame's state into
// arrays with a leading frame axis. Frame 0 is the state after the warm-up.
py::dict simulate(const SchoolParams& params, int frames, double fps, double warmup, int threads) {
  if (frames < 1) throw py::value_error("frames must be at least 1, got " + std::to_string(frames));
  if (!(fps > 0.0 && fps <= 1000.0)) throw py::value_error("fps must be in (0, 1000], got " + std::to_string(fps));
  if (!(warmup >= 0.0 && warmup <= 3600.0)) throw py::value_error("warmup must be in [0, 3600] s, got " + std::to_string(warmup));
  School school(params, threads);
  const py::ssize_t f = frames, n = school.count(), b = shoal::kBoneCount;
  const std::size_t cells = std::size_t(f) * std::size_t(n);
  if (cells * 24 > std::size_t(8) << 30) {
    throw py::value_error("frames x count = " + std::to_string(cells) + " would need more than 8 GB; bake in pieces");
  }
  FloatArray positions({f, n, py::ssize_t(3)}), velocities({f, n, py::ssize_t(3)}), orientations({f, n, py::ssize_t(4)}),
      angles({f, n, b}), frequency({f, n}), phases({f, n});
  FloatArray lengths({n, b}), body({n});
  {
    py::gil_scoped_release release;
    if (warmup > 0.0) school.step(warmup);
    for (py::ssize_t k = 0; k < f; ++k) {
      if (k > 0) school.step(1.0 / fps);
      school.write_positions(positions.mutable_data(k));
      school.write_velocities(velocities.mutable_data(k));
      school.write_orientations(orientations.mutable_data(k));
      school.write_bone_angles(angles.mutable_data(k));
      school.write_tail_beat_frequency(frequency.mutable_data(k));
      school.write_phases(phases.mutable_data(k));
    }
    school.write_bone_lengths(lengths.mutable_data());
    school.write_body_lengths(body.mutable_data());
  }
  py::dict d;
  d["positions"] = positions;
  d["velocities"] = velocities;
  d["orientations"] = orientations;
  d["bone_angles"] = angles;
  d["tail_beat_frequency"] = frequency;
  d["phases"] = phases;
  d["bone_lengths"] = lengths;
  d["body_lengths"] = body;
  return d;
}

void bind_school(py::module_& m) {
  py::class_<School> cls(m, "School", "A school of fish stepped by the seed paper's model.");
  cls.def(py::init<const SchoolParams&, int>(), py::arg("params"), py::arg("threads") = 0,
          "Spawns the school. threads <= 0 uses every hardware thread; results do not depend on it.");
  cls.def("step", [](School& s, double dt) { py::gil_scoped_release r; s.step(dt); }, py::arg("dt"),
          "Advances by dt seconds (split into substeps of at most params.max_substep).");
  cls.def("advance", [](School& s, int frames, double fps) { py::gil_scoped_release r; s.advance(frames, fps); },
          py::arg("frames"), py::arg("fps") = 24.0, "Advances by `frames` frames at `fps` frames a second.");
  cls.def_property_readonly("count", &School::count);
  cls.def_property_readonly("time", &School::time, "simulated time [s]");
  cls.def_property_readonly("substeps", &School::substeps_taken, "substeps taken so far");
  cls.def_property_readonly("params", &School::params);
  cls.def_property_readonly("positions", [](const School& s) { return read(s, {fish(s), 3}, [](const School& a, float* o) { a.write_positions(o); }); }, "(N, 3) float32 [m]");
  cls.def_property_readonly("velocities", [](const School& s) { return read(s, {fish(s), 3}, [](const School& a, float* o) { a.write_velocities(o); }); }, "(N, 3) float32 [m/s]");
  cls.def_property_readonly("orientations", [](const School& s) { return read(s, {fish(s), 4}, [](const School& a, float* o) { a.write_orientations(o); }); }, "(N, 4) float32 unit quaternions w, x, y, z");
  cls.def_property_readonly("bone_angles", [](const School& s) { return read(s, {fish(s), shoal::kBoneCount}, [](const School& a, float* o) { a.write_bone_angles(o); }); }, "(N, 10) float32 [rad]");
  cls.def_property_readonly("bone_lengths", [](const School& s) { return read(s, {fish(s), shoal::kBoneCount}, [](const School& a, float* o) { a.write_bone_lengths(o); }); }, "(N, 10) float32 [m]");
  cls.def_property_readonly("tail_beat_frequency", [](const School& s) { return read(s, {fish(s)}, [](const School& a, float* o) { a.write_tail_beat_frequency(o); }); }, "(N,) float32 [Hz]");
  cls.def_property_readonly("body_lengths", [](const School& s) { return read(s, {fish(s)}, [](const School& a, float* o) { a.write_body_lengths(o); }); }, "(N,) float32 [m]");
  cls.def_property_readonly("phases", [](const School& s) { return read(s, {fish(s)}, [](const School& a, float* o) { a.write_phases(o); }); }, "(N,) float32 [rad]");
  cls.def_property_readonly("swimming_numbers", [](const School& s) { return read(s, {fish(s)}, [](const School& a, float* o) { a.write_swimming_numbers(o); }); }, "(N,) float32, each fish's Sw");
  cls.def_property_readonly("yaw_rates", [](const School& s) { return read(s, {fish(s)}, [](const School& a, float* o) { a.write_yaw_rates(o); }); }, "(N,) float32 smoothed yaw rate [rad/s], positive turning left");
  cls.def("set_state", [](School& s, const py::object& positions, const py::object& velocities) {
    const FloatArray p = checked_array("positions", positions, {fish(s), 3});
    const FloatArray v = checked_array("velocities", velocities, {fish(s), 3});
    s.set_state(p.data(), v.data());
  }, py::arg("positions"), py::arg("velocities"),
     "Replaces positions (N, 3) [m] and velocities (N, 3) [m/s], both float32; the heading follows the velocity.");
  cls.def("set_phases", [](School& s, const py::object& phases) {
    const FloatArray p = checked_array("phases", phases, {fish(s)});
    s.set_phases(p.data());
  }, py::arg("phases"), "Replaces the tail-beat phases (N,) float32 [rad].");
  cls.def("steering", &steering_dict,
          "Each fish's steering requests in the current state: dict of (N, 3) float32 arrays "
          "collision, boundary, alignment, schooling, allocated [m/s^2], and neighbours (N,).");
  cls.def("neighbours", &School::neighbours, py::arg("i"), py::arg("radius"),
          "Indices of the fish within radius [m] of fish i, via the spatial hash, ascending.");
  cls.def_property_readonly("wave_amplitude", [](const School& s) {
    FloatArray a({py::ssize_t(shoal::kBoneCount)});
    for (int k = 0; k < shoal::kBoneCount; ++k) a.mutable_at(k) = float(s.wave_shape().amplitude[k]);
    return a;
  }, "(10,) per-bone wave amplitude A_k at full amplitude [rad]");
  cls.def_property_readonly("wave_delay", [](const School& s) {
    FloatArray a({py::ssize_t(shoal::kBoneCount)});
    for (int k = 0; k < shoal::kBoneCount; ++k) a.mutable_at(k) = float(s.wave_shape().delay[k]);
    return a;
  }, "(10,) per-bone phase delay d_k [rad], growing toward the tail");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "shoal's C++ core: the fish-school model and the ten-bone swimming wave.";
  m.attr("BONE_COUNT") = shoal::kBoneCount;
  m.attr("SNOUT_OFFSET") = shoal::kSnoutOffset;
  m.attr("MAX_COUNT") = shoal::kMaxCount;
  m.def("bone_length_fractions", [] {
    const auto f = shoal::bone_length_fractions();
    return std::vector<double>(f.begin(), f.end());
  }, "Bone lengths as fractions of the body length, head to tail.");
  bind_params(m);
  bind_school(m);
  m.def("simulate", &simulate, py::arg("params"), py::arg("frames"), py::arg("fps") = 24.0, py::arg("warmup") = 0.0,
        py::arg("threads") = 0, "Records `frames` frames; see shoal.simulate.");
}
