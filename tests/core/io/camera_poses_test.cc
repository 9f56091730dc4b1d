#include "core/io/camera_poses.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <string>

#include "tests/core/io/address_space_limit.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;

constexpr double kDeg = std::numbers::pi / 180.0;

// The optical axis and image-top direction the mission angles describe,
// built step by step (not with the parser's z-x-z formula): start looking
// north with the image top up, roll about the optical axis, tilt by the
// pitch about the right axis, turn clockwise by the heading.
struct Axes {
  Eigen::Vector3d forward, up;
};
Axes AxesOfMissionAngles(double heading, double pitch, double roll) {
  Eigen::Vector3d forward(0, 1, 0), up(0, 0, 1), right(1, 0, 0);
  // Roll: clockwise seen from behind = right-handed about forward.
  const Eigen::AngleAxisd r(roll, forward);
  up = r * up;
  right = r * right;
  const Eigen::AngleAxisd p(pitch, Eigen::Vector3d::UnitX());
  forward = p * forward;
  up = p * up;
  const Eigen::AngleAxisd h(-heading, Eigen::Vector3d::UnitZ());
  return {h * forward, h * up};
}

// The camera axes of omega, phi, kappa as Pix4D documents them: the world
// axes rotated by R_x(omega) R_y(phi) R_z(kappa), camera looking along -z.
Axes AxesOfOpk(double omega, double phi, double kappa) {
  const Eigen::Matrix3d m =
      Eigen::AngleAxisd(omega, Eigen::Vector3d::UnitX()).toRotationMatrix() *
      Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      Eigen::AngleAxisd(kappa, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return {-m.col(2), m.col(1)};
}

TEST(MissionAnglesFromOmegaPhiKappa, ZeroIsNadirWithTheImageTopNorth) {
  const MissionAngles a = MissionAnglesFromOmegaPhiKappa(0, 0, 0);
  EXPECT_NEAR(a.pitch_rad, -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(a.heading_rad, 0, 1e-12);
  EXPECT_NEAR(a.roll_rad, 0, 1e-12);
}

TEST(MissionAnglesFromOmegaPhiKappa, KappaTurnsANadirImageCounterclockwise) {
  // Kappa +90 deg turns the image top from north to west (right-handed
  // about the vertical): heading 270.
  const MissionAngles a = MissionAnglesFromOmegaPhiKappa(0, 0, 90 * kDeg);
  EXPECT_NEAR(a.pitch_rad, -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(a.heading_rad, 270 * kDeg, 1e-9);
  EXPECT_NEAR(a.roll_rad, 0, 1e-12);
}

TEST(MissionAnglesFromOmegaPhiKappa, OmegaTiltsTheCameraNorthwards) {
  // Omega 90: the camera looks horizontally north, image top up.
  MissionAngles a = MissionAnglesFromOmegaPhiKappa(90 * kDeg, 0, 0);
  EXPECT_NEAR(a.pitch_rad, 0, 1e-12);
  EXPECT_NEAR(a.heading_rad, 0, 1e-12);
  EXPECT_NEAR(a.roll_rad, 0, 1e-12);
  // Omega 45: oblique, 45 deg below the horizon, towards north.
  a = MissionAnglesFromOmegaPhiKappa(45 * kDeg, 0, 0);
  EXPECT_NEAR(a.pitch_rad, -45 * kDeg, 1e-12);
  EXPECT_NEAR(a.heading_rad, 0, 1e-12);
  EXPECT_NEAR(a.roll_rad, 0, 1e-12);
  // Omega 45 then kappa... as a full oblique view to the east: the
  // camera turned clockwise by 90 deg about the vertical first.
  a = MissionAnglesFromOmegaPhiKappa(0, -45 * kDeg, -90 * kDeg);
  EXPECT_NEAR(a.pitch_rad, -45 * kDeg, 1e-9);
  EXPECT_NEAR(a.heading_rad, 90 * kDeg, 1e-9);
}

TEST(MissionAnglesFromOmegaPhiKappa, MatchesTheCameraAxesOfRandomAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  for (int i = 0; i < 500; ++i) {
    const double o = u(rng), p = u(rng), k = u(rng);
    const MissionAngles a = MissionAnglesFromOmegaPhiKappa(o, p, k);
    ASSERT_GE(a.heading_rad, 0);
    ASSERT_LT(a.heading_rad, 2 * std::numbers::pi);
    ASSERT_GE(a.pitch_rad, -std::numbers::pi / 2);
    ASSERT_LE(a.pitch_rad, std::numbers::pi / 2);
    const Axes want = AxesOfOpk(o, p, k);
    const Axes got =
        AxesOfMissionAngles(a.heading_rad, a.pitch_rad, a.roll_rad);
    EXPECT_LT((want.forward - got.forward).norm(), 1e-9) << o << " " << p;
    EXPECT_LT((want.up - got.up).norm(), 1e-9) << o << " " << p << " " << k;
  }
}

TEST(ParseCameraPoses, ReadsOmegaPhiKappaWithIntrinsics) {
  const auto r = ParseCameraPoses(
      "id,x,y,z,omega,phi,kappa,focal_mm,pixel_um,width_px,height_px\n"
      "DJI_0001.JPG,85000.5,447000.25,120,0,0,0,8.8,2.41,5472,3648\n"
      "DJI_0002.JPG,85010,447000,118.5,45,0,0,,,,\n");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->size(), 2u);
  const CameraPoseRecord& a = (*r)[0];
  EXPECT_EQ(a.id, "DJI_0001.JPG");
  EXPECT_EQ(a.position, Eigen::Vector3d(85000.5, 447000.25, 120));
  EXPECT_NEAR(a.pitch_rad, -std::numbers::pi / 2, 1e-12);
  ASSERT_TRUE(a.intrinsics.has_value());
  EXPECT_DOUBLE_EQ(a.intrinsics->focal_length_m, 8.8e-3);
  EXPECT_DOUBLE_EQ(a.intrinsics->pixel_size_m, 2.41e-6);
  EXPECT_EQ(a.intrinsics->width_px, 5472);
  EXPECT_EQ(a.intrinsics->height_px, 3648);
  EXPECT_NEAR((*r)[1].pitch_rad, -45 * kDeg, 1e-12);
  EXPECT_FALSE((*r)[1].intrinsics.has_value());
}

TEST(ParseCameraPoses, ReadsYawPitchRollDirectly) {
  const auto r = ParseCameraPoses(
      "name;x;y;z;yaw;pitch;roll\n"
      "a;1;2;3;-90;-30;5\n"
      "b;1;2;3;450;0;-190\n");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR((*r)[0].heading_rad, 270 * kDeg, 1e-12);
  EXPECT_NEAR((*r)[0].pitch_rad, -30 * kDeg, 1e-12);
  EXPECT_NEAR((*r)[0].roll_rad, 5 * kDeg, 1e-12);
  EXPECT_NEAR((*r)[1].heading_rad, 90 * kDeg, 1e-12);
  EXPECT_NEAR((*r)[1].roll_rad, 170 * kDeg, 1e-12);
}

TEST(ParseCameraPoses, ReadsMetashapeAndPix4dExports) {
  // Metashape "Omega Phi Kappa" export: comment lines, a commented
  // comma-separated header, tab-separated rows with extra columns.
  const auto m = ParseCameraPoses(
      "# Cameras (2)\r\n"
      "# PhotoID, X, Y, Z, Omega, Phi, Kappa, r11, r12, r13\r\n"
      "IMG_1.JPG\t10.5\t20\t30\t1.5\t-2\t178\t1\t0\t0\r\n"
      "IMG_2.JPG\t11\t20\t30\t0\t0\t0\t1\t0\t0\r\n");
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[0].id, "IMG_1.JPG");
  EXPECT_DOUBLE_EQ((*m)[0].position.x(), 10.5);
  // Metashape "#Label X/Easting ..." and Pix4D's space-separated file.
  const auto l = ParseCameraPoses(
      "#Label\tX/Easting\tY/Northing\tZ/Altitude\tOmega\tPhi\tKappa\n"
      "c1\t1\t2\t3\t0\t0\t0\n");
  ASSERT_TRUE(l.ok()) << l.status();
  EXPECT_EQ((*l)[0].id, "c1");
  const auto p = ParseCameraPoses(
      "imageName X Y Z Omega Phi Kappa X_Accuracy\n"
      "img1.jpg  1.0 2.0 3.0   0.1 0.2 0.3 0.05\n");
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ((*p)[0].id, "img1.jpg");
}

TEST(ReadCameraPosesFile, StreamsAFileAndNamesAMissingOne) {
  vantage::testing::TempDir dir;
  const std::string path = dir.File("cams.csv");
  { std::ofstream(path) << "id,x,y,z,yaw,pitch,roll\nc,1,2,3,10,-90,0\n"; }
  const auto r = ReadCameraPosesFile(path);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->size(), 1u);
  EXPECT_THAT(ReadCameraPosesFile(dir.File("none.csv")),
              StatusIs(absl::StatusCode::kNotFound, HasSubstr("none.csv")));
}

struct Hostile {
  const char* what;
  std::string text;
  const char* message;
};

class HostileCameraPoses : public ::testing::TestWithParam<Hostile> {};

TEST_P(HostileCameraPoses, AreRefusedNamingTheLine) {
  const Hostile& h = GetParam();
  EXPECT_THAT(
      ParseCameraPoses(h.text),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(h.message)))
      << h.what;
  // The file reader says the same.
  vantage::testing::TempDir dir;
  const std::string path = dir.File("h.csv");
  { std::ofstream(path, std::ios::binary) << h.text; }
  EXPECT_THAT(
      ReadCameraPosesFile(path),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(h.message)))
      << h.what;
}

const std::string kHead = "id,x,y,z,omega,phi,kappa\n";

INSTANTIATE_TEST_SUITE_P(
    All, HostileCameraPoses,
    ::testing::Values(
        Hostile{"empty", "", "no header"},
        Hostile{"blank and comments only", "\n# nothing\n\n", "no header"},
        Hostile{"header only", kHead, "no camera poses"},
        Hostile{"truncated line", kHead + "a,1,2,3,0,0\n", "line 2: 6 fields"},
        Hostile{"truncated mid-number", kHead + "a,1,2,3,0,0,1e", "line 2"},
        Hostile{"missing column", "id,x,y,omega,phi,kappa\n", "lacks column"},
        Hostile{"no angles", "id,x,y,z\na,1,2,3\n", "no angles"},
        Hostile{"partial angles", "id,x,y,z,omega,phi\n", "only some"},
        Hostile{"both angle sets", "id,x,y,z,omega,phi,kappa,yaw,pitch,roll\n",
                "both"},
        Hostile{"partial intrinsics", "id,x,y,z,yaw,pitch,roll,focal_mm\n",
                "intrinsics need all"},
        Hostile{"repeated column", "id,x,x,y,z,yaw,pitch,roll\n", "repeated"},
        Hostile{"non-numeric", kHead + "a,1,two,3,0,0,0\n",
                "line 2, column 3 (y): 'two'"},
        Hostile{"nan", kHead + "a,1,2,nan,0,0,0\n", "line 2, column 4"},
        Hostile{"inf", kHead + "a,1,2,3,inf,0,0\n", "line 2, column 5"},
        Hostile{"huge coordinate", kHead + "a,1e300,2,3,0,0,0\n", "outside"},
        Hostile{"overflowing number", kHead + "a,1e999,2,3,0,0,0\n",
                "line 2, column 2"},
        Hostile{"huge angle", kHead + "a,1,2,3,0,1e7,0\n", "column 6"},
        Hostile{"pitch beyond 90", "id,x,y,z,yaw,pitch,roll\na,1,2,3,0,-91,0\n",
                "column 6 (pitch)"},
        Hostile{"bad intrinsics",
                "id,x,y,z,yaw,pitch,roll,focal_mm,pixel_um,width_px,height_px\n"
                "a,1,2,3,0,-90,0,8.8,2.4,5472.5,3648\n",
                "integers"},
        Hostile{"zero focal",
                "id,x,y,z,yaw,pitch,roll,focal_mm,pixel_um,width_px,height_px\n"
                "a,1,2,3,0,-90,0,0,2.4,5472,3648\n",
                "column 8 (focal_mm)"},
        Hostile{"empty id", kHead + ",1,2,3,0,0,0\n", "(id)"},
        Hostile{"duplicate id",
                kHead + "a,1,2,3,0,0,0\nb,1,2,3,0,0,0\n"
                        "a,4,5,6,0,0,0\n",
                "line 4, column 1: id 'a' repeats line 2"},
        Hostile{"overlong line",
                kHead + "a,1,2,3,0,0," + std::string(5000, '0') + "\n",
                "line 2"},
        Hostile{"binary garbage",
                std::string("\x7f"
                            "ELF\x02\x01\x01\0\0\0\xff\xfe,\x01\n\x03",
                            17),
                "lacks column"}));

TEST(ParseCameraPoses, RefusesTooManyRows) {
  std::string text = "id,x,y,z,yaw,pitch,roll\n";
  for (int i = 0; i < 11; ++i)
    text += "c" + std::to_string(i) + ",1,2,3,0,0,0\n";
  CameraPoseLimits limits;
  limits.max_rows = 10;
  EXPECT_THAT(ParseCameraPoses(text, limits),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("line 12: more than 10")));
  limits.max_rows = 11;
  EXPECT_TRUE(ParseCameraPoses(text, limits).ok());
  limits.max_rows = 0;
  EXPECT_THAT(
      ParseCameraPoses(text, limits),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("limits")));
}

TEST(ParseCameraPoses, SurvivesBitFlipsOfAGoodFile) {
  const std::string good =
      "id,x,y,z,omega,phi,kappa,focal_mm,pixel_um,width_px,height_px\n"
      "DJI_0001.JPG,85000.5,447000.25,120,1,2,3,8.8,2.41,5472,3648\n"
      "DJI_0002.JPG,85010,447000,118.5,45,0,0,,,,\n";
  std::mt19937 rng(3);
  int refused = 0;
  for (int i = 0; i < 2000; ++i) {
    std::string t = good;
    const size_t at = rng() % t.size();
    t[at] = static_cast<char>(t[at] ^ (1u << (rng() % 8)));
    const auto r = ParseCameraPoses(t);
    if (!r.ok()) {
      ++refused;
      EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
      continue;
    }
    for (const auto& c : *r) {
      EXPECT_TRUE(c.position.allFinite());
      EXPECT_TRUE(std::isfinite(c.heading_rad) && std::isfinite(c.pitch_rad) &&
                  std::isfinite(c.roll_rad));
    }
  }
  EXPECT_GT(refused, 100);
}

TEST(ReadCameraPosesFile, RefusesA439ByteHostileFileWithoutAllocating) {
  // A header and rows that claim nothing large but end in a truncated,
  // 1e300-sized row: refused within the address-space cap.
  std::string text =
      "id,x,y,z,omega,phi,kappa,focal_mm,pixel_um,width_px,height_px\n";
  while (text.size() < 380)
    text +=
        "c" + std::to_string(text.size()) + ",1,2,3,0,0,0,8.8,2.4,5472,3648\n";
  text += "z,1e300,2,3,0,0,0,8.8,2.4,99999999999999999999";
  text.resize(439, '9');
  ASSERT_EQ(text.size(), 439u);
  vantage::testing::TempDir dir;
  const std::string path = dir.File("h.csv");
  { std::ofstream(path, std::ios::binary) << text; }
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::vantage::testing::ExitRefusedQuickly(
            [&] { return ReadCameraPosesFile(path).status(); });
      },
      ::testing::ExitedWithCode(0), "INVALID_ARGUMENT");
}

}  // namespace
}  // namespace vantage::io
