// The codec under the task-state arrays of state_io.hpp and state_io_6d.hpp: a state struct is
// declared once as a visitor over its named fields (Visit(state, v) calls v(name, field) in layout
// order); these helpers give each field's size, write it as doubles, read it back with checks, and
// build the layout and the header (version, length) every state array starts with.
//
// Field encodings: double, int and bool one value each (bool 0 or 1, int an exact integer);
// Vector3d three; Quaterniond four (w, x, y, z; unit within 1e-6, as RigidBody requires);
// Isometry3d twelve (the top three rows of the 4x4, row-major; must be rigid).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <climits>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"

namespace hapticsim {

// One named field of a state layout: `size` doubles from `offset` (the header is offsets 0 and 1).
struct StateField {
  const char* name;
  int offset;
  int size;
};

namespace state_codec {

inline constexpr int kHeader = 2;  // version, length

constexpr int Size(const double&) { return 1; }
constexpr int Size(const bool&) { return 1; }
constexpr int Size(const int&) { return 1; }
constexpr int Size(const Eigen::Vector3d&) { return 3; }
constexpr int Size(const Eigen::Quaterniond&) { return 4; }
constexpr int Size(const Eigen::Isometry3d&) { return 12; }

inline void Put(double*& out, double value) { *out++ = value; }
inline void Put(double*& out, bool value) { *out++ = value ? 1.0 : 0.0; }
inline void Put(double*& out, int value) { *out++ = static_cast<double>(value); }
inline void Put(double*& out, const Eigen::Vector3d& value) {
  for (int i = 0; i < 3; ++i) *out++ = value[i];
}
inline void Put(double*& out, const Eigen::Quaterniond& value) {
  *out++ = value.w();
  *out++ = value.x();
  *out++ = value.y();
  *out++ = value.z();
}
inline void Put(double*& out, const Eigen::Isometry3d& value) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) *out++ = value.matrix()(r, c);
  }
}

// Reads fields of the state named `what` ("task state", ...): messages read "<what>: <field>: ...".
class Reader {
 public:
  explicit Reader(const char* what) : what_(what) {}

  std::string Where(const char* name) const { return std::string(what_) + ": " + name; }

  void Get(const char* name, const double* in, double& value) const { value = Finite(name, in, 0); }
  void Get(const char* name, const double* in, bool& value) const {
    const double v = Finite(name, in, 0);
    if (v != 0.0 && v != 1.0) throw std::invalid_argument(Where(name) + ": must be 0 or 1, got " + Format(v));
    value = v == 1.0;
  }
  void Get(const char* name, const double* in, int& value) const {
    const double v = Finite(name, in, 0);
    if (v != std::floor(v) || v < static_cast<double>(INT_MIN) || v > static_cast<double>(INT_MAX)) {
      throw std::invalid_argument(Where(name) + ": must be an integer, got " + Format(v));
    }
    value = static_cast<int>(v);
  }
  void Get(const char* name, const double* in, Eigen::Vector3d& value) const {
    for (int i = 0; i < 3; ++i) value[i] = Finite(name, in, i, true);
  }
  void Get(const char* name, const double* in, Eigen::Quaterniond& value) const {
    const Eigen::Quaterniond q(Finite(name, in, 0, true), Finite(name, in, 1, true), Finite(name, in, 2, true),
                               Finite(name, in, 3, true));
    if (!(std::abs(q.norm() - 1.0) <= 1e-6)) {
      throw std::invalid_argument(Where(name) + ": must be a unit quaternion (w, x, y, z), norm " + Format(q.norm()));
    }
    value = q;
  }
  void Get(const char* name, const double* in, Eigen::Isometry3d& value) const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) m(r, c) = Finite(name, in, 4 * r + c, true);
    }
    value.matrix() = m;
    RequireRigid(Where(name), value);
  }

  // Throws std::invalid_argument unless `data` holds `size` values with the header of `version`.
  void CheckHeader(const double* data, std::size_t size, int version, int expected_size) const {
    if (data == nullptr && size > 0) throw std::invalid_argument("data: must not be null");
    const std::string expected =
        "expected " + std::to_string(expected_size) + " values (version " + std::to_string(version) + ")";
    if (size < 1) throw std::invalid_argument(std::string(what_) + ": " + expected + ", got none");
    if (data[0] != static_cast<double>(version)) {
      throw std::invalid_argument(std::string(what_) + ": version: expected " + std::to_string(version) + ", got " +
                                  Format(data[0]) + " (a state written by another version of hapticsim?)");
    }
    if (size != static_cast<std::size_t>(expected_size)) {
      throw std::invalid_argument(std::string(what_) + ": " + expected + ", got " + std::to_string(size));
    }
    if (data[1] != static_cast<double>(expected_size)) {
      throw std::invalid_argument(std::string(what_) + ": length: expected " + std::to_string(expected_size) +
                                  ", got " + Format(data[1]));
    }
  }

 private:
  // in[i], or std::invalid_argument naming the field (and the element of a vector or pose).
  double Finite(const char* name, const double* in, int i, bool indexed = false) const {
    if (!std::isfinite(in[i])) {
      throw std::invalid_argument(Where(name) + ": non-finite value " + Format(in[i]) +
                                  (indexed ? " at element " + std::to_string(i) : std::string()));
    }
    return in[i];
  }

  const char* what_;
};

// The layout of `State` (header first) from its visitor; std::logic_error if it does not add up to `size`.
template <typename State, typename Visit>
std::vector<StateField> Layout(Visit visit, int size) {
  std::vector<StateField> fields = {{"version", 0, 1}, {"length", 1, 1}};
  int offset = kHeader;
  const State s;
  visit(s, [&](const char* name, const auto& field) {
    fields.push_back({name, offset, Size(field)});
    offset += Size(field);
  });
  if (offset != size) throw std::logic_error("state layout: the declared size disagrees with the fields");
  return fields;
}

// Writes the header and every field of `state` to `out` (the layout's size doubles).
template <typename State, typename Visit>
void Write(const State& state, Visit visit, int version, int size, double* out) {
  if (out == nullptr) throw std::invalid_argument("out: must not be null");
  double* p = out;
  Put(p, static_cast<double>(version));
  Put(p, static_cast<double>(size));
  visit(state, [&](const char* /*name*/, const auto& field) { Put(p, field); });
}

// Reads every field of a checked array into `state` (the caller checked the header).
template <typename State, typename Visit>
void Read(const Reader& reader, const double* data, Visit visit, State& state) {
  const double* p = data + kHeader;
  visit(state, [&](const char* name, auto& field) {
    reader.Get(name, p, field);
    p += Size(field);
  });
}

// One state type's array codec: its visitor, version and size, and the name its messages start with.
// state_io.hpp's and state_io_6d.hpp's functions are these; each adds the checks of its own state.
template <typename State, typename Visit>
class Codec {
 public:
  Codec(Visit visit, int version, int size, const char* what)
      : visit_(visit), version_(version), size_(size), reader_(what) {}

  std::vector<StateField> Layout() const { return state_codec::Layout<State>(visit_, size_); }
  void Get(const State& state, double* out) const { Write(state, visit_, version_, size_, out); }
  std::vector<double> Get(const State& state) const {
    std::vector<double> out(static_cast<std::size_t>(size_));
    Get(state, out.data());
    return out;
  }
  // The state of `size` doubles, header and fields checked (std::invalid_argument naming the field).
  State Read(const double* data, std::size_t size) const {
    reader_.CheckHeader(data, size, version_, size_);
    State next;
    state_codec::Read(reader_, data, visit_, next);
    return next;
  }

 private:
  Visit visit_;
  int version_;
  int size_;
  Reader reader_;
};

}  // namespace state_codec
}  // namespace hapticsim
