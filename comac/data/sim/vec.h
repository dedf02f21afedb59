// Small 3-vector math for the simulator (float, value type).
#pragma once
#include <cmath>

namespace comac::data::sim {

struct Vec3 {
  float x = 0, y = 0, z = 0;
  constexpr Vec3() = default;
  constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
  constexpr Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3 operator*(float s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3 operator*(const Vec3& o) const { return {x * o.x, y * o.y, z * o.z}; }  // per component
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  Vec3& operator+=(const Vec3& o) {
    x += o.x, y += o.y, z += o.z;
    return *this;
  }
  Vec3& operator*=(float s) {
    x *= s, y *= s, z *= s;
    return *this;
  }
};

constexpr Vec3 operator*(float s, const Vec3& v) { return v * s; }
constexpr float dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(const Vec3& v) { return std::sqrt(dot(v, v)); }
inline Vec3 normalize(const Vec3& v) {
  float l = length(v);
  return l > 0 ? v * (1.0f / l) : v;
}
constexpr Vec3 lerp(const Vec3& a, const Vec3& b, float t) { return a + (b - a) * t; }
constexpr float clamp01(float v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }
constexpr float smoothstep(float e0, float e1, float x) {
  float t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}
// Rotation about z by yaw (radians).
inline Vec3 rotate_z(const Vec3& v, float c, float s) { return {c * v.x - s * v.y, s * v.x + c * v.y, v.z}; }
inline Vec3 from_degrees_rgb(float r, float g, float b) { return {r / 255.0f, g / 255.0f, b / 255.0f}; }

constexpr float kPi = 3.14159265358979f;
constexpr float deg2rad(float d) { return d * (kPi / 180.0f); }

}  // namespace comac::data::sim
