#include <cmath>

#include "flexmap/core/error.h"
#include "flexmap/geometry/transform.h"
#include "support/catch.h"

using flexmap::geometry::Rigid3;

namespace {
constexpr double kTol = 1e-12;
}

TEST_CASE("quaternion w x y z builds the expected rotation", "[geometry][transform]") {
  // 90 deg about +z: w = cos 45, z = sin 45. +x -> +y, yaw = pi / 2.
  const double h = std::sqrt(0.5);
  const Rigid3 t = Rigid3::from_quaternion(h, 0, 0, h, Eigen::Vector3d(1, 2, 3));
  CHECK((t.rotate(Eigen::Vector3d::UnitX()) - Eigen::Vector3d::UnitY()).norm() < kTol);
  CHECK(t.yaw() == Approx(M_PI / 2).margin(kTol));
  CHECK((t.apply(Eigen::Vector3d(1, 0, 0)) - Eigen::Vector3d(1, 3, 3)).norm() < kTol);
  // Round trip back to (w, x, y, z).
  const Eigen::Vector4d q = t.quaternion_wxyz();
  CHECK((q - Eigen::Vector4d(h, 0, 0, h)).norm() < kTol);
  // A non-unit quaternion is normalised: (2, 0, 0, 0) is the identity.
  CHECK((Rigid3::from_quaternion(2, 0, 0, 0, Eigen::Vector3d::Zero()).rotation - Eigen::Matrix3d::Identity()).norm() <
        kTol);
}

TEST_CASE("compose and inverse", "[geometry][transform]") {
  const Rigid3 a = Rigid3::from_quaternion(0.9, 0.1, -0.3, 0.2, Eigen::Vector3d(4, -1, 0.5));
  const Rigid3 b = Rigid3::from_yaw(0.7, Eigen::Vector3d(-2, 3, 1));
  const Eigen::Vector3d p(0.3, -7.0, 2.0);
  CHECK(((a * b).apply(p) - a.apply(b.apply(p))).norm() < kTol);
  const Rigid3 id = a * a.inverse();
  CHECK((id.rotation - Eigen::Matrix3d::Identity()).norm() < kTol);
  CHECK(id.translation.norm() < kTol);
  CHECK((a.inverse().apply(a.apply(p)) - p).norm() < kTol);
  // Column-wise apply: [3, N] -> [3, N], same as point-wise.
  Eigen::Matrix3Xd pts(3, 2);
  pts.col(0) = p;
  pts.col(1) = Eigen::Vector3d(1, 1, 1);
  const Eigen::Matrix3Xd out = a.apply(pts);
  CHECK((out.col(0) - a.apply(p)).norm() < kTol);
  CHECK((out.col(1) - a.apply(Eigen::Vector3d(1, 1, 1))).norm() < kTol);
  CHECK(b.yaw() == Approx(0.7).margin(kTol));
}

TEST_CASE("angle helpers", "[geometry][transform]") {
  CHECK(flexmap::geometry::wrap_angle(3 * M_PI) == Approx(M_PI).margin(kTol));
  CHECK(flexmap::geometry::wrap_angle(-M_PI) == Approx(M_PI).margin(kTol));
  CHECK(flexmap::geometry::wrap_angle(-0.5) == Approx(-0.5).margin(kTol));
  const Eigen::Vector2d v = flexmap::geometry::rotation_2d(M_PI / 2) * Eigen::Vector2d(1, 0);
  CHECK((v - Eigen::Vector2d(0, 1)).norm() < kTol);
}

TEST_CASE("bad rigid transforms throw flexmap::Error", "[geometry][transform]") {
  CHECK_THROWS_AS(Rigid3::from_quaternion(0, 0, 0, 0, Eigen::Vector3d::Zero()), flexmap::Error);
  CHECK_THROWS_AS(Rigid3::from_quaternion(NAN, 0, 0, 0, Eigen::Vector3d::Zero()), flexmap::Error);
  CHECK_THROWS_AS(Rigid3::from_quaternion(1, 0, 0, 0, Eigen::Vector3d(0, NAN, 0)), flexmap::Error);
  CHECK_THROWS_WITH(Rigid3::from_lists({1, 0, 0}, {0, 0, 0}, "sample abc"), Catch::Contains("sample abc"));
  CHECK_THROWS_AS(Rigid3::from_lists({1, 0, 0, 0}, {0, 0}), flexmap::Error);
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 0) = 2;
  CHECK_THROWS_AS(Rigid3::from_matrix(m, Eigen::Vector3d::Zero()), flexmap::Error);
  CHECK_THROWS_AS(Rigid3::from_yaw(NAN), flexmap::Error);
  m = -Eigen::Matrix3d::Identity();  // det -1: a reflection
  CHECK_THROWS_AS(Rigid3::from_matrix(m, Eigen::Vector3d::Zero()), flexmap::Error);
}
