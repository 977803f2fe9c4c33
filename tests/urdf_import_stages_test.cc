// The URDF import's pure stages on geometry chosen here, against values computed by hand: fixed
// links merged by the parallel-axis theorem, the plane of motion from the hinge axes, and the
// reduction of each link to the two-link parameters and angle offsets.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "brachio/common/error.h"
#include "interop/urdf_import_internal.h"

namespace {

using namespace brachio;
using interop::internal::Body;
using interop::internal::Frame;
using interop::internal::HingeAxes;
using interop::internal::LinkInertial;
using interop::internal::PlaneOfMotion;
using Eigen::Matrix3d;
using Eigen::Vector3d;

// Sums of a few products of short decimals: rounding only.
constexpr double kTight = 1e-12;

Matrix3d RotX(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Matrix3d RotZ(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

Frame At(const Vector3d& t, const Matrix3d& R = Matrix3d::Identity()) { return {R, t}; }

LinkInertial Link(const std::string& name, const Frame& frame, double mass, const Frame& origin, const Matrix3d& I) {
  LinkInertial l;
  l.link = name;
  l.frame = frame;
  l.has_inertial = true;
  l.mass = mass;
  l.origin = origin;
  l.inertia = I;
  return l;
}

void ExpectMatrixNear(const Matrix3d& actual, const Matrix3d& expected, double tolerance) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(actual(i, j), expected(i, j), tolerance) << "entry (" << i << ", " << j << ")";
    }
  }
}

void ExpectVectorNear(const Vector3d& actual, const Vector3d& expected, double tolerance) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(actual[i], expected[i], tolerance) << "component " << i;
}

// The plane of a chain hanging in the root frame's y-z plane with link 1's frame the root's:
// n = x, up = z, right = up × n = y.
PlaneOfMotion YzPlane() {
  PlaneOfMotion plane;
  plane.normal = plane.normal_root = Vector3d::UnitX();
  plane.up = Vector3d::UnitZ();
  plane.right = Vector3d::UnitY();
  plane.name = "yz";
  return plane;
}

// --- merging fixed links --------------------------------------------------------------------------------

TEST(MergeFixedLinks, ParallelAxisTheoremByHand) {
  // The body frame sits at (0.2, -0.1, 1.5) in the root frame, unrotated. Link "arm": 2 kg at
  // (0, 0, -0.1) in the body, its inertial frame turned 90 deg about z, so diag(0.02, 0.01, 0.03)
  // there is diag(0.01, 0.02, 0.03) in the body's axes. Link "hook", fixed to it at (0, 0.3, -0.4)
  // and turned 90 deg about x: 1 kg at its origin, diag(0.004, 0.005, 0.006) there is
  // diag(0.004, 0.006, 0.005) in the body's axes. Link "marker" has no <inertial>.
  const Vector3d body_origin(0.2, -0.1, 1.5);
  const Frame body = At(body_origin);
  const std::vector<LinkInertial> links = {
      Link("arm", body, 2.0, At(Vector3d(0.0, 0.0, -0.1), RotZ(M_PI / 2)), Vector3d(0.02, 0.01, 0.03).asDiagonal()),
      Link("hook", At(body_origin + Vector3d(0.0, 0.3, -0.4), RotX(M_PI / 2)), 1.0, Frame{},
           Vector3d(0.004, 0.005, 0.006).asDiagonal()),
      [&] {
        LinkInertial marker;
        marker.link = "marker";
        marker.frame = At(body_origin + Vector3d(5.0, 5.0, 5.0));
        return marker;
      }()};
  const Body b = interop::internal::MergeFixedLinks(links, body);
  EXPECT_EQ(b.links, (std::vector<std::string>{"arm", "hook", "marker"}));
  EXPECT_NEAR(b.mass, 3.0, kTight);
  // (2 (0, 0, -0.1) + 1 (0, 0.3, -0.4)) / 3
  ExpectVectorNear(b.com, Vector3d(0.0, 0.1, -0.2), kTight);
  // d_arm = (0, -0.1, 0.1): 2 (|d|² E − d dᵀ) = [[0.04, 0, 0], [0, 0.02, 0.02], [0, 0.02, 0.02]];
  // d_hook = (0, 0.2, -0.2): 1 (|d|² E − d dᵀ) = [[0.08, 0, 0], [0, 0.04, 0.04], [0, 0.04, 0.04]].
  Matrix3d expected;
  expected << 0.01 + 0.004 + 0.04 + 0.08, 0.0, 0.0,  //
      0.0, 0.02 + 0.006 + 0.02 + 0.04, 0.02 + 0.04,   //
      0.0, 0.02 + 0.04, 0.03 + 0.005 + 0.02 + 0.04;
  ExpectMatrixNear(b.inertia, expected, kTight);
  EXPECT_NEAR(b.inertia(0, 0), 0.134, kTight);
  EXPECT_NEAR(b.inertia(1, 2), 0.06, kTight);
}

TEST(MergeFixedLinks, ALinkIsExpressedInTheRotatedBodyFrame) {
  // The body frame is turned 90 deg about z at the root's origin; a link at (0, 0.5, 0) of the
  // root, unrotated, is at (0.5, 0, 0) of the body, and its diag(1, 2, 3) g·m² is diag(2, 1, 3) there.
  const Frame body = At(Vector3d::Zero(), RotZ(M_PI / 2));
  const Body b = interop::internal::MergeFixedLinks(
      {Link("arm", At(Vector3d(0.0, 0.5, 0.0)), 1.5, Frame{}, Vector3d(1e-3, 2e-3, 3e-3).asDiagonal())}, body);
  EXPECT_NEAR(b.mass, 1.5, kTight);
  ExpectVectorNear(b.com, Vector3d(0.5, 0.0, 0.0), kTight);
  ExpectMatrixNear(b.inertia, Vector3d(2e-3, 1e-3, 3e-3).asDiagonal().toDenseMatrix(), kTight);
}

TEST(MergeFixedLinks, MasslessLinksLeaveTheCentreOfMassAtTheOrigin) {
  LinkInertial a, b;
  a.link = "a";
  b.link = "b";
  b.frame = At(Vector3d(0.1, 0.2, 0.3));
  const Body body = interop::internal::MergeFixedLinks({a, b}, Frame{});
  EXPECT_EQ(body.links, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(body.mass, 0.0);
  EXPECT_EQ(body.com, Vector3d::Zero());
  EXPECT_EQ(body.inertia, Matrix3d::Zero());
}

// --- the plane of motion ----------------------------------------------------------------------------------

HingeAxes Axes(const Vector3d& pivot, const Vector3d& elbow) { return {"pivot", "elbow", pivot, elbow}; }

TEST(DetectPlaneOfMotion, AxesAlongXGiveTheYzPlane) {
  const Frame link2_in_1 = At(Vector3d(0.0, 0.0, -0.3));
  const PlaneOfMotion plane = interop::internal::DetectPlaneOfMotion(
      Axes(Vector3d(2.0, 0.0, 0.0), Vector3d(1.0, 0.0, 0.0)), Frame{}, link2_in_1, interop::Plane::kAuto, "t.urdf");
  EXPECT_EQ(plane.name, "yz");
  ExpectVectorNear(plane.normal, Vector3d::UnitX(), kTight);
  ExpectVectorNear(plane.normal_root, Vector3d::UnitX(), kTight);
  ExpectVectorNear(plane.up, Vector3d::UnitZ(), kTight);
  ExpectVectorNear(plane.right, Vector3d::UnitY(), kTight);  // z × x
  EXPECT_EQ(plane.theta2_sign, 1.0);
  // The requested plane, when it is this one, is accepted.
  EXPECT_EQ(interop::internal::DetectPlaneOfMotion(Axes(Vector3d::UnitX(), Vector3d::UnitX()), Frame{}, link2_in_1,
                                                   interop::Plane::kYZ, "t.urdf")
                .name,
            "yz");
}

TEST(DetectPlaneOfMotion, AnElbowAxisAgainstThePivotsFlipsTheSign) {
  const PlaneOfMotion plane = interop::internal::DetectPlaneOfMotion(
      Axes(Vector3d::UnitX(), -Vector3d::UnitX()), Frame{}, At(Vector3d(0.0, 0.0, -0.3)), interop::Plane::kAuto, "t");
  EXPECT_EQ(plane.theta2_sign, -1.0);
  // The elbow's axis is in link 2's frame: link 2 turned 180 deg about z makes its −x link 1's +x.
  const PlaneOfMotion turned = interop::internal::DetectPlaneOfMotion(
      Axes(Vector3d::UnitX(), -Vector3d::UnitX()), Frame{}, At(Vector3d(0.0, 0.0, -0.3), RotZ(M_PI)),
      interop::Plane::kAuto, "t");
  EXPECT_EQ(turned.theta2_sign, 1.0);
}

TEST(DetectPlaneOfMotion, TheNormalIsThePivotAxisInTheRootFrame) {
  // Link 1 turned 90 deg about z: its x axis is the root's y, the plane x-z.
  const PlaneOfMotion xz = interop::internal::DetectPlaneOfMotion(
      Axes(Vector3d::UnitX(), Vector3d::UnitX()), At(Vector3d(1.0, 2.0, 3.0), RotZ(M_PI / 2)), Frame{},
      interop::Plane::kAuto, "t");
  EXPECT_EQ(xz.name, "xz");
  ExpectVectorNear(xz.normal, Vector3d::UnitX(), kTight);
  ExpectVectorNear(xz.normal_root, Vector3d::UnitY(), kTight);
  ExpectVectorNear(xz.up, Vector3d::UnitZ(), kTight);  // the rotation about z keeps the vertical
  // Turned 30 deg: a vertical plane along no root axis.
  const PlaneOfMotion oblique = interop::internal::DetectPlaneOfMotion(
      Axes(Vector3d::UnitX(), Vector3d::UnitX()), At(Vector3d::Zero(), RotZ(M_PI / 6)), Frame{},
      interop::Plane::kAuto, "t");
  ExpectVectorNear(oblique.normal_root, Vector3d(std::sqrt(3.0) / 2, 0.5, 0.0), kTight);
  EXPECT_EQ(oblique.name.rfind("normal (", 0), 0u) << oblique.name;
}

// The error a stage throws, with its source and field.
template <typename F>
brachio::InputError ErrorOf(F&& f) {
  try {
    f();
  } catch (const brachio::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return brachio::InputError("", "", "");
}

TEST(DetectPlaneOfMotion, RefusesChainsThatAreNotPlanarOrNotVertical) {
  const auto detect = [](const Vector3d& pivot, const Vector3d& elbow, interop::Plane requested) {
    return [=] {
      interop::internal::DetectPlaneOfMotion(Axes(pivot, elbow), Frame{}, Frame{}, requested, "t.urdf");
    };
  };
  // Crossed hinges.
  EXPECT_EQ(ErrorOf(detect(Vector3d::UnitX(), Vector3d::UnitY(), interop::Plane::kAuto)).field(), "joint elbow");
  // Hinges along the vertical: a horizontal plane.
  EXPECT_EQ(ErrorOf(detect(Vector3d::UnitZ(), Vector3d::UnitZ(), interop::Plane::kAuto)).field(), "joint pivot");
  // Not the plane asked for.
  const InputError other = ErrorOf(detect(Vector3d::UnitX(), Vector3d::UnitX(), interop::Plane::kXZ));
  EXPECT_EQ(other.source(), "t.urdf");
  EXPECT_EQ(other.field(), "joint pivot");
  // A zero axis.
  EXPECT_EQ(ErrorOf(detect(Vector3d::Zero(), Vector3d::UnitX(), interop::Plane::kAuto)).field(), "joint pivot");
  EXPECT_EQ(ErrorOf(detect(Vector3d::UnitX(), Vector3d::Zero(), interop::Plane::kAuto)).field(), "joint elbow");
}

// --- the reduction to two links ---------------------------------------------------------------------------

TEST(ReduceLinks, LengthsCentresOfMassAndInertiasByHand) {
  const PlaneOfMotion plane = YzPlane();
  // Link 2 is turned alpha about the normal at the elbow, 0.3 m below the pivot (and 0.02 m
  // along the normal, which does not enter).
  const double alpha = 0.3;
  const Frame link2_in_1 = At(Vector3d(0.02, 0.0, -0.3), RotX(alpha));

  Body body1;
  body1.links = {"upper"};
  body1.mass = 1.2;
  body1.com = Vector3d(0.01, 0.05, -0.2);
  body1.inertia << 0.1, 0.02, 0.0, 0.02, 0.3, 0.0, 0.0, 0.0, 0.4;
  const interop::ReducedLink l1 = interop::internal::ReduceLink1(body1, link2_in_1, plane, "elbow", "t.urdf");
  EXPECT_EQ(l1.links, body1.links);
  EXPECT_EQ(l1.mass, 1.2);
  EXPECT_NEAR(l1.length, 0.3, kTight);
  EXPECT_NEAR(l1.lc, 0.2, kTight);           // along the axis (0, -1) of the plane
  EXPECT_NEAR(l1.com_offset, 0.05, kTight);  // along (1, 0), the axis turned 90 deg CCW
  EXPECT_NEAR(l1.com_normal, 0.01, kTight);
  EXPECT_NEAR(l1.inertia, 0.1, kTight);      // I_xx: the normal is x

  // In link 2's own frame the tip is 0.25 m straight down (and 0.03 m along the normal), the
  // centre of mass 0.1 m down and 0.03 m to the right: the turn by alpha changes neither.
  Body body2;
  body2.links = {"lower", "hook"};
  body2.mass = 0.8;
  body2.com = Vector3d(0.005, 0.03, -0.1);
  body2.inertia << 0.07, 0.01, 0.02, 0.01, 0.5, 0.0, 0.02, 0.0, 0.6;
  const Vector3d tip_in_2(0.03, 0.0, -0.25);
  const interop::ReducedLink l2 =
      interop::internal::ReduceLink2(body2, link2_in_1, tip_in_2, plane, "hook", "--tip-frame");
  EXPECT_EQ(l2.links, body2.links);
  EXPECT_EQ(l2.mass, 0.8);
  EXPECT_NEAR(l2.length, 0.25, kTight);
  EXPECT_NEAR(l2.lc, 0.1, kTight);
  EXPECT_NEAR(l2.com_offset, 0.03, kTight);
  EXPECT_NEAR(l2.com_normal, 0.005, kTight);
  EXPECT_NEAR(l2.inertia, 0.07, kTight);  // a turn about x keeps I_xx

  const interop::internal::AngleOffsets angles = interop::internal::ComputeAngleOffsets(link2_in_1, tip_in_2, plane);
  EXPECT_NEAR(angles.theta1, 0.0, kTight);    // the elbow straight below the pivot
  EXPECT_NEAR(angles.theta2, alpha, kTight);  // the tip line turned alpha from link 1's
}

TEST(ReduceLinks, AngleOffsetsFromTheDownwardVerticalWrapToMinusPiPi) {
  const PlaneOfMotion plane = YzPlane();
  const Vector3d tip_in_2(0.0, 0.0, -0.25);
  // The elbow at beta from the downward vertical (CCW about x: toward +y), link 2 turned alpha.
  const auto offsets = [&](double beta, double alpha) {
    const Frame link2_in_1 = At(Vector3d(0.0, 0.3 * std::sin(beta), -0.3 * std::cos(beta)), RotX(alpha));
    return interop::internal::ComputeAngleOffsets(link2_in_1, tip_in_2, plane);
  };
  EXPECT_NEAR(offsets(0.4, 0.3).theta1, 0.4, kTight);
  EXPECT_NEAR(offsets(0.4, 0.3).theta2, 0.3 - 0.4, kTight);
  // 2 - (-2) = 4 rad is -2.283 rad once wrapped.
  EXPECT_NEAR(offsets(-2.0, 2.0).theta1, -2.0, kTight);
  EXPECT_NEAR(offsets(-2.0, 2.0).theta2, 4.0 - 2.0 * M_PI, kTight);
}

TEST(ReduceLinks, RefusesLinksWithoutALengthInThePlane) {
  const PlaneOfMotion plane = YzPlane();
  Body body;
  body.links = {"l"};
  // The elbow on the pivot's axis (along the normal).
  const InputError elbow = ErrorOf([&] {
    interop::internal::ReduceLink1(body, At(Vector3d(0.3, 0.0, 0.0)), plane, "elbow", "t.urdf");
  });
  EXPECT_EQ(elbow.source(), "t.urdf");
  EXPECT_EQ(elbow.field(), "joint elbow");
  // The tip on the elbow's axis.
  const InputError tip = ErrorOf([&] {
    interop::internal::ReduceLink2(body, At(Vector3d(0.0, 0.0, -0.3)), Vector3d(0.1, 0.0, 0.0), plane, "point",
                                   "--tip");
  });
  EXPECT_EQ(tip.source(), "--tip");
  EXPECT_NE(tip.message().find("'point' lies on the elbow's axis"), std::string::npos) << tip.message();
}

}  // namespace
