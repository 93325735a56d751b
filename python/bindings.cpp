// The one file that knows about Python: binds the C++ core as the private module shoal._core.
//
// Arrays cross the boundary as float32 (Blender's own float), C-contiguous, with their shapes
// checked here; a wrong shape or dtype is a ValueError that names the argument and both
// shapes. std::invalid_argument from the core becomes ValueError. The GIL is released around
// the pure C++ loops only.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "navigation_field.h"
#include "nearest_neighbours.h"
#include "number_text.h"
#include "params.h"
#include "school.h"
#include "simd_path.h"
#include "swim_wave.h"
#include "triangle_mesh.h"

#include <memory>
#include <optional>
#include <type_traits>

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

// Checks a (rows, columns) array of dtype T, any number of rows; returns it typed.
template <class T>
py::array_t<T, py::array::c_style> checked_rows(const char* name, const py::handle& value, py::ssize_t columns) {
  const char* dtype = std::is_same<T, float>::value ? "float32" : "int32";
  if (!py::isinstance<py::array>(value)) {
    throw py::value_error(std::string(name) + " must be a numpy array of shape (N, " + std::to_string(columns) +
                          ") and dtype " + dtype + ", got " + std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  const py::array array = py::reinterpret_borrow<py::array>(value);
  std::vector<py::ssize_t> got(array.shape(), array.shape() + array.ndim());
  if (got.size() != 2 || got[1] != columns) {
    throw py::value_error(std::string(name) + " must have shape (N, " + std::to_string(columns) + "), got " + shape_text(got));
  }
  if (!array.dtype().is(py::dtype::of<T>())) {
    throw py::value_error(std::string(name) + " must have dtype " + dtype + ", got " + std::string(py::str(array.dtype())));
  }
  if (!(array.flags() & py::array::c_style)) throw py::value_error(std::string(name) + " must be C-contiguous");
  return py::reinterpret_borrow<py::array_t<T, py::array::c_style>>(array);
}

// --- Scalar arguments ---------------------------------------------------------------------
//
// A Python int has no size, and pybind's casters turn one past a C int (or past a double) into
// an unreadable "incompatible function arguments" TypeError. So whole-number and real
// arguments arrive as objects and are converted here: a value out of range is a ValueError
// naming the argument and its range; something that is not a number at all a TypeError.

// The value of a whole-number argument (anything with __index__: int, numpy integers; not bool,
// not 2.5); *out_overflow is -1 or +1 for one past the range of a long long, else 0.
long long whole_value(const char* name, const py::handle& value, int* out_overflow) {
  if (py::isinstance<py::bool_>(value) || py::isinstance<py::float_>(value)) {
    throw py::value_error(std::string(name) + " must be a whole number, got " + std::string(py::repr(value)));
  }
  if (!PyIndex_Check(value.ptr())) {
    throw py::type_error(std::string(name) + " must be an integer, got " +
                         std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  const py::object whole = py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()));
  if (!whole) throw py::error_already_set();
  return PyLong_AsLongLongAndOverflow(whole.ptr(), out_overflow);
}

// The argument as Python writes it, for a message: 1000000000000, not 1e+12.
std::string whole_text(const py::handle& value) {
  return std::string(py::str(py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()))));
}

// A whole-number argument in [lo, hi], as a C int.
int whole_argument(const char* name, const py::handle& value, long long lo, long long hi) {
  int overflow = 0;
  const long long v = whole_value(name, value, &overflow);
  if (overflow == 0 && v >= lo && v <= hi) return int(v);
  throw py::value_error(std::string(name) + " must be at least " + std::to_string(lo) + " and at most " +
                        std::to_string(hi) + ", got " + whole_text(value));
}

// Threads: at most kMaxThreads; any number at or below 0, however far, means one per usable CPU.
int threads_argument(const py::handle& value) {
  int overflow = 0;
  const long long v = whole_value("threads", value, &overflow);
  if (overflow < 0 || (overflow == 0 && v <= 0)) return 0;
  if (overflow == 0 && v <= shoal::kMaxThreads) return int(v);
  throw py::value_error("threads must be at most " + std::to_string(shoal::kMaxThreads) +
                        " (0 or less: one per CPU the process may use), got " + whole_text(value));
}

// A real number as a double: an int too big for one is +-infinity, which the range checks
// after this reject by name.
double real_argument(const char* name, const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) {  // True is 1 to Python, never a time or a rate
    throw py::type_error(std::string(name) + " must be a number, got bool");
  }
  if (PyLong_Check(value.ptr())) {
    const double d = PyLong_AsDouble(value.ptr());
    if (!(d == -1.0 && PyErr_Occurred())) return d;
    PyErr_Clear();
    return py::int_(0) < py::reinterpret_borrow<py::int_>(value) ? INFINITY : -INFINITY;
  }
  try {
    return py::cast<double>(value);
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(name) + " must be a number, got " +
                         std::string(py::str(py::type::of(value).attr("__name__"))));
  }
}

using Mesh = shoal::TriangleMesh;
using MeshPtr = std::shared_ptr<const Mesh>;

MeshPtr mesh_or_null(const py::object& value, const char* name) {
  if (value.is_none()) return nullptr;
  if (!py::isinstance<Mesh>(value)) {
    throw py::type_error(std::string(name) + " must be a shoal.Obstacles mesh or None, got " +
                         std::string(py::str(py::type::of(value).attr("__name__"))));
  }
  return value.cast<std::shared_ptr<Mesh>>();
}

// A predator's radius (m): no fish comes within it (plus min_approach), so one past the range
// of positions would throw the school past it too.
void check_predator_radius(float radius) {
  if (!(radius >= 0.0f && radius <= shoal::kMaxCoordinate)) {
    throw py::value_error("predator radii must be in [0, " + shoal::number_text(shoal::kMaxCoordinate) + "] m, got " +
                          shoal::number_text(radius));
  }
}

std::vector<shoal::Predator> predators_from(const py::object& positions, const py::object& velocities, const py::object& radii) {
  const auto p = checked_rows<float>("predator positions", positions, 3);
  const auto v = checked_rows<float>("predator velocities", velocities, 3);
  const FloatArray r = checked_array("predator radii", radii, {p.shape(0)});
  if (v.shape(0) != p.shape(0)) {
    throw py::value_error("predator velocities must have shape " + shape_text({p.shape(0), 3}) + ", got " +
                          shape_text({v.shape(0), 3}));
  }
  std::vector<shoal::Predator> out(p.shape(0));
  for (py::ssize_t k = 0; k < p.shape(0); ++k) {
    for (int a = 0; a < 3; ++a) {
      out[k].position[a] = p.at(k, a);
      out[k].velocity[a] = v.at(k, a);
    }
    out[k].radius = r.at(k);
    shoal::validate_point("predator positions", &out[k].position.x, " for predator " + std::to_string(k));
    if (!std::isfinite(out[k].velocity.x + out[k].velocity.y + out[k].velocity.z)) {
      throw py::value_error("predator " + std::to_string(k) + " has a non-finite velocity");
    }
    check_predator_radius(out[k].radius);
  }
  return out;
}

shoal::Goal goal_from(const py::object& points, bool loop) {
  shoal::Goal goal;
  goal.loop = loop;
  if (points.is_none()) return goal;
  const auto p = checked_rows<float>("goal points", points, 3);
  for (py::ssize_t k = 0; k < p.shape(0); ++k) {
    const glm::vec3 q(p.at(k, 0), p.at(k, 1), p.at(k, 2));
    shoal::validate_point("goal points", &q.x, " for point " + std::to_string(k));
    goal.points.push_back(q);
  }
  return goal;
}

void bind_mesh(py::module_& m) {
  py::class_<Mesh, std::shared_ptr<Mesh>> cls(m, "Obstacles", R"doc(
A static triangle mesh in world space (metres), with a bounding-volume hierarchy: obstacles the
fish steer round and never cross, or, passed as a container, a closed tank they stay inside.)doc");
  cls.def(py::init([](const py::object& vertices, const py::object& triangles) {
            const auto v = checked_rows<float>("vertices", vertices, 3);
            const auto t = checked_rows<std::int32_t>("triangles", triangles, 3);
            if (t.shape(0) == 0) throw py::value_error("triangles must hold at least one triangle, got shape (0, 3)");
            auto mesh = std::make_shared<Mesh>(v.data(), int(v.shape(0)), t.data(), int(t.shape(0)));
            if (mesh->empty()) throw py::value_error("every triangle is degenerate (zero area)");
            return mesh;
          }),
          py::arg("vertices"), py::arg("triangles"),
          "vertices (V, 3) float32 [m]; triangles (T, 3) int32 vertex indices.");
  cls.def_property_readonly("triangle_count", &Mesh::triangle_count, "triangles kept (degenerate ones dropped)");
  cls.def_property_readonly("bounds", [](const Mesh& mesh) {
    const glm::vec3 lo = mesh.bounds_min(), hi = mesh.bounds_max();
    return py::make_tuple(py::make_tuple(lo.x, lo.y, lo.z), py::make_tuple(hi.x, hi.y, hi.z));
  }, "((xmin, ymin, zmin), (xmax, ymax, zmax)) [m]");
  cls.def("contains", [](const Mesh& mesh, double x, double y, double z) { return mesh.contains(glm::vec3(x, y, z)); },
          py::arg("x"), py::arg("y"), py::arg("z"), "Whether the point lies inside (for closed meshes).");
  cls.def("first_hit", [](const Mesh& mesh, const py::object& a, const py::object& b) -> py::object {
    const FloatArray pa = checked_array("a", a, {3}), pb = checked_array("b", b, {3});
    shoal::validate_point("a", pa.data());
    shoal::validate_point("b", pb.data());
    float t = 0.0f;
    glm::vec3 n;
    if (!mesh.first_hit(glm::vec3(pa.at(0), pa.at(1), pa.at(2)), glm::vec3(pb.at(0), pb.at(1), pb.at(2)), &t, &n)) return py::none();
    return py::float_(t);
  }, py::arg("a"), py::arg("b"), "Fraction along the segment a -> b ((3,) float32) of its first crossing, or None.");
  cls.def("closest_point", [](const Mesh& mesh, const py::object& p, double max_distance) -> py::object {
    const FloatArray pp = checked_array("p", p, {3});
    shoal::validate_point("p", pp.data());
    if (!(max_distance >= 0.0)) throw py::value_error("max_distance must be at least 0 m, got " + shoal::number_text(max_distance));
    glm::vec3 q, n;
    if (!mesh.closest_point(glm::vec3(pp.at(0), pp.at(1), pp.at(2)), float(max_distance), &q, &n)) return py::none();
    FloatArray out({py::ssize_t(3)});
    for (int a = 0; a < 3; ++a) out.mutable_at(a) = q[a];
    return out;
  }, py::arg("p"), py::arg("max_distance"), "Closest point of the mesh within max_distance [m] of p, or None.");
}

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
  if (PyAnySet_Check(value.ptr())) {  // no order: which number is x?
    throw py::value_error(std::string(name) + " must be 3 numbers (m) in order, got a set");
  }
  std::vector<double> v;
  try {
    v = py::cast<std::vector<double>>(value);
  } catch (const py::cast_error&) {
    throw py::value_error(std::string(name) + " must be 3 numbers (m), got " + std::string(py::repr(value)));
  }
  if (v.size() != 3) {
    throw py::value_error(std::string(name) + " must be 3 numbers (m), got " + std::to_string(v.size()));
  }
  if (std::string(name) != "boundary_size") {
    shoal::validate_point(name, v.data());  // a point
  } else {
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(v[a])) throw py::value_error(std::string(name) + " must be finite, got " + std::string(py::repr(value)));
      if (v[a] <= 0.0) throw py::value_error(std::string(shoal::kBoundarySizeRule) + ", got " + std::string(py::repr(value)));
    }
  }
  for (int a = 0; a < 3; ++a) out[a] = v[a];
}

double scalar_from_python(const shoal::ParamInfo& info, const py::handle& value) {
  // bool is an int in Python, but count=True is a mistake, not a count.
  if (py::isinstance<py::bool_>(value) || !py::hasattr(value, "__float__")) {
    throw py::value_error(std::string(info.name) + " must be a number, got " + std::string(py::repr(value)));
  }
  const double d = real_argument(info.name, value);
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
  if (name == "spawn_center") return set_vector("spawn_center", p.spawn_center, value);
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
  d["spawn_center"] = py::make_tuple(p.spawn_center[0], p.spawn_center[1], p.spawn_center[2]);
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
      [](SchoolParams& p, const py::object& v) { set_field(p, "boundary_center", v); },
      "container centre [m], each coordinate within +-MAX_COORDINATE (10,000 m)");
  cls.def_property(
      "boundary_size", [](const SchoolParams& p) { return py::make_tuple(p.boundary_size[0], p.boundary_size[1], p.boundary_size[2]); },
      [](SchoolParams& p, const py::object& v) { set_field(p, "boundary_size", v); },
      "box half-extents, or the sphere's radius as the first number [m]; the container lies within +-MAX_COORDINATE on each axis");
  cls.def_property(
      "spawn_center", [](const SchoolParams& p) { return py::make_tuple(p.spawn_center[0], p.spawn_center[1], p.spawn_center[2]); },
      [](SchoolParams& p, const py::object& v) { set_field(p, "spawn_center", v); },
      "point the school spawns around [m], each coordinate within +-MAX_COORDINATE (10,000 m), with the spawn "
      "sphere (spawn_radius)");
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
  // Anything else: not ours to compare (Python then says unequal), not a TypeError, so that
  // `params == None` and `params in [None, ...]` work.
  cls.def("__eq__", [](const SchoolParams&, const py::object&) {
    return py::reinterpret_borrow<py::object>(Py_NotImplemented);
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
      schooling({n, py::ssize_t(3)}), allocated({n, py::ssize_t(3)}), flee({n, py::ssize_t(3)}), goal({n, py::ssize_t(3)});
  py::array_t<int> neighbours(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      collision.mutable_at(i, a) = b.requests[i].collision[a];
      boundary.mutable_at(i, a) = b.requests[i].boundary[a];
      alignment.mutable_at(i, a) = b.requests[i].alignment[a];
      schooling.mutable_at(i, a) = b.requests[i].schooling[a];
      flee.mutable_at(i, a) = b.requests[i].flee[a];
      goal.mutable_at(i, a) = b.requests[i].goal[a];
      allocated.mutable_at(i, a) = b.allocated[i][a];
    }
    neighbours.mutable_at(i) = b.requests[i].neighbours;
  }
  py::dict d;
  d["collision"] = collision;
  d["boundary"] = boundary;
  d["alignment"] = alignment;
  d["schooling"] = schooling;
  d["flee"] = flee;
  d["goal"] = goal;
  d["allocated"] = allocated;
  d["neighbours"] = neighbours;
  return d;
}

// Runs `frames` frames at `fps` after `warmup` seconds, recording every frame's state into
// arrays with a leading frame axis. Frame 0 is the state after the warm-up.
py::dict simulate(const SchoolParams& params, const py::object& frames_arg, const py::object& fps_arg,
                  const py::object& warmup_arg, const py::object& threads_arg, const py::object& obstacles,
                  const py::object& container, const py::object& predator_paths, const py::object& predator_radii,
                  const py::object& goal_points, bool goal_loop) {
  const int frames = whole_argument("frames", frames_arg, 1, std::numeric_limits<int>::max());
  const double fps = real_argument("fps", fps_arg), warmup = real_argument("warmup", warmup_arg);
  const int threads = threads_argument(threads_arg);
  shoal::require_frame_rate(fps);
  if (!(warmup >= 0.0 && warmup <= 3600.0)) throw py::value_error("warmup must be in [0, 3600] s, got " + shoal::number_text(warmup));
  // Predator paths: (P, frames, 3) float32, a position per recorded frame.
  // P is read off the array's first axis only once it is known to be an array of three axes.
  const bool hunted = !predator_paths.is_none();
  const bool array = py::isinstance<py::array>(predator_paths);
  const int axes = array ? int(py::reinterpret_borrow<py::array>(predator_paths).ndim()) : 0;
  if (hunted && axes != 3) {
    const std::string got = array ? std::to_string(axes) + " axes"
                                  : std::string(py::str(py::type::of(predator_paths).attr("__name__")));
    throw py::value_error("predator paths must be a numpy array of shape (predators, " + std::to_string(frames) +
                          ", 3), got " + got);
  }
  const py::ssize_t predators = hunted ? py::reinterpret_borrow<py::array>(predator_paths).shape(0) : 0;
  FloatArray paths = hunted ? checked_array("predator paths", predator_paths, {predators, py::ssize_t(frames), 3}) : FloatArray();
  FloatArray radii = hunted ? checked_array("predator radii", predator_radii, {predators}) : FloatArray();
  const shoal::Goal goal = goal_from(goal_points, goal_loop);
  School school(params, threads, mesh_or_null(obstacles, "obstacles"), mesh_or_null(container, "container"));
  school.set_goal(goal);
  const py::ssize_t f = frames, n = school.count(), b = shoal::kBoneCount;
  const std::size_t cells = std::size_t(f) * std::size_t(n);
  // Per frame and fish: positions, velocities (3 floats each), the orientation (4), the bone
  // angles (kBoneCount), the frequency and the phase (1 each).
  const std::size_t bytes_each = sizeof(float) * (3 + 3 + 4 + std::size_t(b) + 1 + 1);
  if (cells * bytes_each > std::size_t(8) << 30) {
    throw py::value_error("frames x count = " + std::to_string(cells) + " would need more than 8 GB; bake in pieces");
  }
  std::vector<shoal::Predator> hunters(predators);
  for (py::ssize_t k = 0; k < predators; ++k) {
    hunters[k].radius = radii.at(k);
    check_predator_radius(hunters[k].radius);
    for (py::ssize_t q = 0; q < f; ++q) {
      shoal::validate_point("predator positions", paths.data(k, q), " for predator " + std::to_string(k) + " at frame " + std::to_string(q));
    }
  }
  FloatArray positions({f, n, py::ssize_t(3)}), velocities({f, n, py::ssize_t(3)}), orientations({f, n, py::ssize_t(4)}),
      angles({f, n, b}), frequency({f, n}), phases({f, n});
  FloatArray lengths({n, b}), body({n});
  {
    py::gil_scoped_release release;
    // Predators are absent during the warm-up. It is stepped in equal pieces of at most a step's
    // kMaxStep (one piece up to that: a warm-up of up to a minute is exactly one step(warmup)).
    const int pieces = int(std::ceil(warmup / shoal::kMaxStep));
    for (int k = 0; k < pieces; ++k) school.step(warmup / pieces);
    for (py::ssize_t k = 0; k < f; ++k) {
      if (k > 0) {
        // Each predator moves from its place at frame k - 1 to its place at frame k.
        for (py::ssize_t h = 0; h < predators; ++h) {
          for (int a = 0; a < 3; ++a) {
            hunters[h].position[a] = paths.at(h, k - 1, a);
            hunters[h].velocity[a] = float((paths.at(h, k, a) - paths.at(h, k - 1, a)) * fps);
          }
        }
        if (predators) school.set_predators(hunters);
        school.step(1.0 / fps);
      }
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

glm::vec3 point_from(const char* name, const py::handle& value) {
  const FloatArray a = checked_array(name, value, {3});
  const glm::vec3 p(a.at(0), a.at(1), a.at(2));
  shoal::validate_point(name, &p.x);
  return p;
}

void bind_navigation(py::module_& m) {
  using shoal::NavigationField;
  py::class_<NavigationField, std::shared_ptr<NavigationField>> cls(m, "NavigationField", R"doc(
The goal's navigation field (cpp/navigation_field.h), built on its own for inspection and tests:
a lattice of cubic cells over a box, cells blocked within half a cell diagonal of a mesh, and the
length of the shortest way to a target from every free cell over the 26 neighbours, each step
costing max(|d|, |dz| / sin max_pitch).)doc");
  cls.def(py::init([](const py::object& lo, const py::object& hi, double cell, const py::object& obstacles,
                      const py::object& container) {
            auto field = std::make_shared<NavigationField>();
            field->lay_out(point_from("lo", lo), point_from("hi", hi), float(cell), mesh_or_null(obstacles, "obstacles"),
                           mesh_or_null(container, "container"));
            return field;
          }),
          py::arg("lo"), py::arg("hi"), py::arg("cell"), py::arg("obstacles") = py::none(),
          py::arg("container") = py::none(),
          "Lays the lattice over the box lo - hi (3,) float32 [m] with cells of `cell` m (grown until "
          "there are at most 2**18) and marks the cells the meshes block.");
  cls.def("sweep", [](NavigationField& f, const py::object& target, double max_pitch) {
            return f.sweep(point_from("target", target), float(max_pitch));
          },
          py::arg("target"), py::arg("max_pitch") = 1.5707963267948966,
          "Distances to the target (3,) float32 [m] for fish that climb at most max_pitch [rad]; False "
          "if no free cell near the target sees it.");
  cls.def_property_readonly("cell_size", &NavigationField::cell_size, "[m]");
  cls.def_property_readonly("shape", [](const NavigationField& f) {
    return py::make_tuple(f.dims()[0], f.dims()[1], f.dims()[2]);
  }, "cells along x, y, z");
  cls.def_property_readonly("origin", [](const NavigationField& f) {
    return py::make_tuple(f.origin().x, f.origin().y, f.origin().z);
  }, "the lattice's low corner [m]; cell (i, j, k) is centred at origin + (i + 1/2, j + 1/2, k + 1/2) cell_size");
  cls.def_property_readonly("blocked", [](const NavigationField& f) {
    const int* d = f.dims();
    py::array_t<bool> out({d[0], d[1], d[2]});
    auto w = out.mutable_unchecked<3>();
    for (int i = 0; i < d[0]; ++i)
      for (int j = 0; j < d[1]; ++j)
        for (int k = 0; k < d[2]; ++k) w(i, j, k) = f.blocked(i, j, k);
    return out;
  }, "(nx, ny, nz) bool, the cells a mesh blocks");
  cls.def_property_readonly("distances", [](const NavigationField& f) {
    const int* d = f.dims();
    FloatArray out({d[0], d[1], d[2]});
    auto w = out.mutable_unchecked<3>();
    for (int i = 0; i < d[0]; ++i)
      for (int j = 0; j < d[1]; ++j)
        for (int k = 0; k < d[2]; ++k) w(i, j, k) = f.swept() ? f.cell_distance(i, j, k) : INFINITY;
    return out;
  }, "(nx, ny, nz) float32 [m], the swept distance of each cell to the target; inf where not reached");
  cls.def("downhill", [](const NavigationField& f, const py::object& p) {
    const glm::vec3 d = f.downhill(point_from("p", p));
    return py::make_tuple(d.x, d.y, d.z);
  }, py::arg("p"), "The unit way on toward the target from p (3,) [m] that a fish there takes; zeros if none.");
}

void bind_school(py::module_& m) {
  py::class_<School> cls(m, "School", "A school of fish stepped by the seed paper's model.");
  cls.def(py::init([](const SchoolParams& params, const py::object& threads, const py::object& obstacles,
                      const py::object& container) {
            return std::make_unique<School>(params, threads_argument(threads), mesh_or_null(obstacles, "obstacles"),
                                            mesh_or_null(container, "container"));
          }),
          py::arg("params"), py::arg("threads") = 0, py::arg("obstacles") = py::none(), py::arg("container") = py::none(),
          "Spawns the school: every fish, its whole body, outside the obstacles and inside the container and "
          "the box or sphere of the params; ValueError, saying how many fish there is room for, if the school "
          "does not fit. threads <= 0 uses one per CPU the process may run on (its affinity: taskset, a "
          "cpuset), at most 1024; results do not depend on it; School.threads says how many. When several schools or processes step at once, give each a "
          "share of the cores. Use a school from one Python thread at a "
          "time: stepping releases the GIL, and a second thread reading or changing the same school "
          "meanwhile is not guarded against.");
  cls.def("set_obstacles", [](School& s, const py::object& mesh) { s.set_obstacles(mesh_or_null(mesh, "obstacles")); },
          py::arg("obstacles"), "Obstacles (a shoal.Obstacles) the fish stay outside of, or None; ValueError, changing\n"
          "nothing, if a fish is inside one.");
  cls.def("set_container", [](School& s, const py::object& mesh) { s.set_container(mesh_or_null(mesh, "container")); },
          py::arg("container"), "A closed mesh (a shoal.Obstacles) the fish stay inside, or None; ValueError, changing\n"
          "nothing, if a fish is outside it.");
  cls.def("set_predators", [](School& s, const py::object& positions, const py::object& velocities, const py::object& radii) {
            s.set_predators(predators_from(positions, velocities, radii));
          },
          py::arg("positions"), py::arg("velocities"), py::arg("radii"),
          "Predators now: positions (P, 3) [m], velocities (P, 3) [m/s], radii (P,) [m], float32. Between "
          "calls each moves on at its velocity.");
  cls.def("set_goal", [](School& s, const py::object& points, bool loop) { s.set_goal(goal_from(points, loop)); },
          py::arg("points"), py::arg("loop") = false,
          "A target (one point) or a path (several), (K, 3) float32 [m]; None clears it.");
  cls.def("step", [](School& s, const py::object& dt_arg) {
            const double dt = real_argument("dt", dt_arg);
            py::gil_scoped_release r;
            s.step(dt);
          }, py::arg("dt"),
          "Advances by dt seconds (split into substeps of at most params.max_substep).");
  cls.def("advance", [](School& s, const py::object& frames_arg, const py::object& fps_arg) {
            const int frames = whole_argument("frames", frames_arg, 0, std::numeric_limits<int>::max());
            const double fps = real_argument("fps", fps_arg);
            py::gil_scoped_release r;
            s.advance(frames, fps);
          },
          py::arg("frames"), py::arg("fps") = 24.0, "Advances by `frames` frames at `fps` frames a second.");
  cls.def_property_readonly("count", &School::count);
  cls.def_property_readonly("threads", &School::threads, "threads the school steps on (threads <= 0 at creation: one per CPU the process may run on)");
  cls.def_property_readonly("time", &School::time, "simulated time [s]");
  cls.def_property_readonly("substeps", &School::substeps_taken, "substeps taken so far");
  cls.def_property_readonly("neighbour_list_rebuilds", &School::neighbour_list_rebuilds,
                            "how many substeps rebuilt the grid and the neighbour lists (docs/model.md)");
  cls.def("_neighbour_lists", [](const School& s) {
            const shoal::NeighbourLists::Contents c = s.neighbour_list_contents();
            const py::ssize_t n = py::ssize_t(c.lists.size());
            py::list lists;
            for (const std::vector<int>& l : c.lists) lists.append(py::array_t<int>(py::ssize_t(l.size()), l.data()));
            py::dict d;
            d["lists"] = lists;
            d["positions"] = FloatArray({n, py::ssize_t(3)}, c.positions.data());
            d["skins"] = FloatArray(n, c.skins.data());
            d["lengths"] = FloatArray(n, c.lengths.data());
            d["nearby_skins"] = FloatArray(n, c.nearby_skins.data());
            return d;
          },
          "Testing only: the neighbour lists of the last rebuild, by slot (lists of slots), with the positions, "
          "skins [m], lengths [m] and scan skins [m] they were built from; empty while the grid is scanned.");
  cls.def_property_readonly("neighbour_grid_substeps", &School::neighbour_grid_substeps,
                            "how many substeps sensed the fish from a grid alone, while neighbour lists would "
                            "have lasted two substeps or fewer (docs/model.md)");
  cls.def_property_readonly("navigation_field_rebuilds", &School::navigation_field_rebuilds,
                            "how many times the goal's navigation field has been swept: when first needed, then "
                            "whenever the target moved more than a cell (a path goal) or the lattice was laid out "
                            "anew; 0 without meshes or a goal (docs/model.md)");
  // A copy: changing it must not change the running school, which validated its own.
  cls.def_property_readonly("params", [](const School& s) { return s.params(); });
  cls.def_property_readonly("threat", &School::threat,
                            "the school's threat level, 0 - 1: 1 while a fish is within predator_reaction_distance "
                            "of a predator, then decaying as exp(-t / threat_memory)");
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
  cls.def_property_readonly("sensed_neighbours", [](const School& s) { return read(s, {fish(s)}, [](const School& a, float* o) { a.write_sensed(o); }); }, "(N,) float32 how many fish each fish sensed (within its perception radius, in any direction) in the last substep, from the positions that substep began at; 0 before the first");
  cls.def_property_readonly("turning_round", [](const School& s) { return read(s, {fish(s)}, [](const School& a, float* o) { a.write_turning_round(o); }); }, "(N,) float32 +1 (-1) while a fish turns round to its left (right), because it was asked to slow below min_speed; else 0");
  cls.def_property_readonly("wander_rates", [](const School& s) { return read(s, {fish(s), 2}, [](const School& a, float* o) { a.write_wander_rates(o); }); }, "(N, 2) float32 [rad/s] the random part of each fish's turn rate, to its left and upward (wander, wander_time); 0 at the spawn");
  cls.def("set_state", [](School& s, const py::object& positions, const py::object& velocities) {
    const FloatArray p = checked_array("positions", positions, {fish(s), 3});
    const FloatArray v = checked_array("velocities", velocities, {fish(s), 3});
    s.set_state(p.data(), v.data());
  }, py::arg("positions"), py::arg("velocities"),
     "Replaces positions (N, 3) [m] and velocities (N, 3) [m/s], both float32; the heading follows the velocity.\n"
     "ValueError, changing nothing, for a position inside an obstacle or outside the container, box or sphere,\n"
     "or a speed of 0 or over 1,000 m/s (the next step brings any fish within max_speed).");
  cls.def("set_phases", [](School& s, const py::object& phases) {
    const FloatArray p = checked_array("phases", phases, {fish(s)});
    s.set_phases(p.data());
  }, py::arg("phases"), "Replaces the tail-beat phases (N,) float32 [rad].");
  cls.def("steering", &steering_dict,
          "Each fish's steering requests in the current state: dict of (N, 3) float32 arrays "
          "collision, boundary, alignment, schooling, allocated [m/s^2], and neighbours (N,).");
  cls.def("neighbours", [](const School& s, const py::object& i, const py::object& radius) {
            int overflow = 0;
            const long long fish = whole_value("i", i, &overflow);
            if (overflow != 0 || fish < 0 || fish >= s.count()) {
              throw py::value_error("fish index " + whole_text(i) + " out of range [0, " + std::to_string(s.count()) + ")");
            }
            return s.neighbours(int(fish), real_argument("radius", radius));
          }, py::arg("i"), py::arg("radius"),
          "Indices of the fish within radius [m] of fish i, via the uniform grid, ascending.");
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
  m.attr("MAX_COORDINATE") = shoal::kMaxCoordinate;
  m.def("bone_length_fractions", [] {
    const auto f = shoal::bone_length_fractions();
    return std::vector<double>(f.begin(), f.end());
  }, "Bone lengths as fractions of the body length, head to tail.");
  bind_params(m);
  bind_mesh(m);
  bind_navigation(m);
  bind_school(m);
  m.def("simulate", &simulate, py::arg("params"), py::arg("frames"), py::arg("fps") = 24.0, py::arg("warmup") = 0.0,
        py::arg("threads") = 0, py::arg("obstacles") = py::none(), py::arg("container") = py::none(),
        py::arg("predator_paths") = py::none(), py::arg("predator_radii") = py::none(),
        py::arg("goal_points") = py::none(), py::arg("goal_loop") = false, "Records `frames` frames; see shoal.simulate.");

  // SIMD path of the kernels (cpp/simd_path.h): results are the same bits on every path.
  m.def(
      "nearest_neighbour_distances",
      [](py::array_t<double, py::array::c_style | py::array::forcecast> points) {
        std::vector<py::ssize_t> got(points.shape(), points.shape() + points.ndim());
        if (points.ndim() != 2 || points.shape(1) != 3) {
          throw py::value_error("points must have shape (N, 3), got " + shape_text(got));
        }
        py::array_t<double> out(points.shape(0));
        {
          py::gil_scoped_release r;
          shoal::nearest_neighbour_distances(points.data(), int(points.shape(0)), out.mutable_data());
        }
        return out;
      },
      py::arg("points"),
      "Each point's distance to its nearest other point, (N,) float64 [m], exact (in double), through a "
      "uniform grid in about O(N); points (N, 3) [m], N >= 2, finite. ValueError otherwise.");
  m.def("simd_path", [] { return std::string(shoal::kernels().name); },
        "The SIMD path the kernels run now: 'avx512', 'avx2' or 'baseline'.");
  m.def("simd_paths", &shoal::available_simd_paths, "The SIMD paths this CPU can run, baseline first.");
  m.def("set_simd_path", [](const std::string& name) { shoal::set_simd_path(name); }, py::arg("name"),
        "Runs the kernels on 'baseline', 'avx2', 'avx512' or 'auto' (the best this CPU runs; the default unless "
        "the environment variable SHOAL_SIMD says otherwise). ValueError for a path the CPU cannot run.");
  m.def(
      "_elementary",
      [](const std::string& name, py::array_t<float, py::array::c_style | py::array::forcecast> x,
         std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>> y) {
        const std::vector<std::string> names = {"sin", "cos", "log", "atan2"};
        const auto found = std::find(names.begin(), names.end(), name);
        if (found == names.end()) throw std::invalid_argument("no elementary function '" + name + "'");
        const int function = int(found - names.begin());
        if ((function == 3) != y.has_value()) throw std::invalid_argument("atan2 takes y and x; the others x alone");
        if (y && y->size() != x.size()) throw std::invalid_argument("y and x must have the same size");
        py::array_t<float> out(x.size());
        shoal::kernels().elementary(function, x.data(), y ? y->data() : nullptr, int(x.size()), out.mutable_data());
        return out;
      },
      py::arg("name"), py::arg("x"), py::arg("y") = py::none(),
      "Testing only: the kernels' sin, cos, log or atan2(y, x) on the current SIMD path, float32.");
  m.def("_set_contact_early_outs", [](bool on) { shoal::set_contact_early_outs(on); }, py::arg("enabled"),
        "Testing only: False makes the personal-space test skip its exact early-outs.");
  m.def("_set_nearby_skin_bound", [](bool on) { shoal::set_nearby_skin_bound(on); }, py::arg("enabled"),
        "Testing only: False makes list rebuilds scan as far as the school's widest skin round every fish.");
  const std::string simd_problem = shoal::simd_environment_problem();
  if (!simd_problem.empty() && PyErr_WarnEx(PyExc_RuntimeWarning, simd_problem.c_str(), 1) != 0) {
    throw py::error_already_set();
  }
}
