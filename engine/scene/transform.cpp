#include "engine/scene/transform.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace apm {

Transform::Transform() : m_{} {
    for (int i = 0; i < 4; ++i) m_[size_t(i * 5)] = 1;
}

Transform Transform::from_rows(const std::array<double, 16>& rows) {
    Transform t;
    t.m_ = rows;
    return t;
}

Transform Transform::translate(Vec3d v) {
    Transform t;
    for (int i = 0; i < 3; ++i) t.m_[size_t(i * 4 + 3)] = v[size_t(i)];
    return t;
}

Transform Transform::scale(Vec3d s) {
    Transform t;
    for (int i = 0; i < 3; ++i) t.m_[size_t(i * 5)] = s[size_t(i)];
    return t;
}

Transform Transform::rotate(Vec3d axis, double degrees) {
    const double len =
        std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    const double x = axis[0] / len, y = axis[1] / len, z = axis[2] / len;
    const double rad = degrees * std::numbers::pi / 180;
    const double s = std::sin(rad), c = std::cos(rad), k = 1 - c;
    // Rodrigues' rotation formula.
    return from_rows({x * x * k + c, x * y * k - z * s, x * z * k + y * s, 0,  //
                      x * y * k + z * s, y * y * k + c, y * z * k - x * s, 0,  //
                      x * z * k - y * s, y * z * k + x * s, z * z * k + c, 0,  //
                      0, 0, 0, 1});
}

Transform operator*(const Transform& a, const Transform& b) {
    std::array<double, 16> r{};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            double sum = 0;
            for (int k = 0; k < 4; ++k) sum += a.at(i, k) * b.at(k, j);
            r[size_t(i * 4 + j)] = sum;
        }
    return Transform::from_rows(r);
}

Transform Transform::then(const Transform& next) const { return next * *this; }

Vec3d Transform::point(Vec3d p) const {
    Vec3d r = vector(p);
    for (int i = 0; i < 3; ++i) r[size_t(i)] += at(i, 3);
    return r;
}

Vec3d Transform::vector(Vec3d v) const {
    Vec3d r{};
    for (int i = 0; i < 3; ++i)
        r[size_t(i)] = at(i, 0) * v[0] + at(i, 1) * v[1] + at(i, 2) * v[2];
    return r;
}

Vec3d Transform::normal(Vec3d n) const {
    // inverse(A)^T = cofactor(A) / det(A); the cofactor matrix alone has the right
    // direction for det > 0, and the sign of det fixes it otherwise.
    const auto a = [&](int i, int j) { return at(i, j); };
    double cof[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3,
                      j2 = (j + 2) % 3;
            cof[i][j] = a(i1, j1) * a(i2, j2) - a(i1, j2) * a(i2, j1);
        }
    const double sign = determinant() < 0 ? -1 : 1;
    Vec3d r{};
    for (int i = 0; i < 3; ++i)
        r[size_t(i)] = sign * (cof[i][0] * n[0] + cof[i][1] * n[1] + cof[i][2] * n[2]);
    return r;
}

bool Transform::finite() const {
    return std::all_of(m_.begin(), m_.end(), [](double v) { return std::isfinite(v); });
}

bool Transform::affine() const {
    return at(3, 0) == 0 && at(3, 1) == 0 && at(3, 2) == 0 && at(3, 3) == 1;
}

double Transform::determinant() const {
    return at(0, 0) * (at(1, 1) * at(2, 2) - at(1, 2) * at(2, 1)) -
           at(0, 1) * (at(1, 0) * at(2, 2) - at(1, 2) * at(2, 0)) +
           at(0, 2) * (at(1, 0) * at(2, 1) - at(1, 1) * at(2, 0));
}

namespace {
double column_length(const Transform& t, int j) {
    return std::sqrt(t.at(0, j) * t.at(0, j) + t.at(1, j) * t.at(1, j) +
                     t.at(2, j) * t.at(2, j));
}
}  // namespace

bool Transform::singular() const {
    // |det| is the volume of the column parallelepiped; relative to the product of the
    // column lengths it is the sine-like measure of how flat it is (1 for orthogonal).
    const double scale =
        column_length(*this, 0) * column_length(*this, 1) * column_length(*this, 2);
    return !(scale > 0) || !(std::fabs(determinant()) > 1e-9 * scale);
}

double Transform::uniform_scale() const {
    const double s = column_length(*this, 0);
    if (!(s > 0)) return 0;
    for (int j = 0; j < 3; ++j) {
        if (std::fabs(column_length(*this, j) - s) > 1e-6 * s) return 0;
        for (int k = j + 1; k < 3; ++k) {
            double d = 0;
            for (int i = 0; i < 3; ++i) d += at(i, j) * at(i, k);
            if (std::fabs(d) > 1e-6 * s * s) return 0;
        }
    }
    return s;
}

}  // namespace apm
