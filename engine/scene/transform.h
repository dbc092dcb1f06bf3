// Affine transforms of shape entries (docs/SCENE_FORMAT.md, "Transforms"): a 4x4 matrix
// in double precision, so that a long list of small rotations composes without the
// error single precision would add. Parsing lives in the loaders; this is the math.
#pragma once

#include <array>

#include "engine/scene/vec3.h"

namespace apm {

using Vec3d = std::array<double, 3>;

class Transform {
  public:
    Transform();  // the identity
    // The 16 entries of a 4x4 matrix, row by row (Mitsuba's <matrix> order).
    static Transform from_rows(const std::array<double, 16>& rows);
    static Transform translate(Vec3d t);
    static Transform scale(Vec3d s);
    // A right-handed rotation about `axis` (need not be unit length; not zero) by
    // `degrees`: counter-clockwise when the axis points at the viewer.
    static Transform rotate(Vec3d axis, double degrees);

    // `next` applied after this one: next * this.
    Transform then(const Transform& next) const;
    friend Transform operator*(const Transform& a, const Transform& b);

    double at(int row, int col) const { return m_[size_t(row * 4 + col)]; }
    const std::array<double, 16>& rows() const { return m_; }

    Vec3d point(Vec3d p) const;   // the matrix times (p, 1), affine part only
    Vec3d vector(Vec3d v) const;  // the linear part times v
    // A surface normal: the inverse transpose of the linear part times n.
    Vec3d normal(Vec3d n) const;

    bool finite() const;
    bool affine() const;  // the last row is (0, 0, 0, 1)
    // The determinant of the linear (upper-left 3x3) part.
    double determinant() const;
    // The linear part has no (numerically) zero volume relative to its own scale.
    bool singular() const;
    // A mirroring transform (determinant < 0) turns a surface's winding around.
    bool mirrors() const { return determinant() < 0; }
    // The factor s when the linear part is s times a rotation or reflection (all columns
    // orthogonal with equal length, relative tolerance 1e-6); 0 when it is not.
    double uniform_scale() const;

  private:
    std::array<double, 16> m_;
};

inline Vec3d to_vec3d(Vec3 v) { return {v.x, v.y, v.z}; }
inline Vec3 to_vec3(const Vec3d& v) { return {float(v[0]), float(v[1]), float(v[2])}; }

}  // namespace apm
