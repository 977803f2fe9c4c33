// URDF import: the one file that talks to urdfdom (and the TinyXML it parses with).
#include "brachio/interop/urdf_import.h"

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <set>

#include "brachio/common/error.h"
#include "brachio/common/version.h"
#include "brachio/io/hash.h"
#include "brachio/io/read_file.h"
#include "common/yaml_io.h"

namespace brachio::interop {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// A rigid transform: p_parent = R p_child + t.
struct Frame {
  Matrix3d R = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();
  Frame operator*(const Frame& o) const { return {R * o.R, R * o.t + t}; }
  Frame Inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
};

Frame FromPose(const urdf::Pose& pose) {
  Frame f;
  Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  if (q.norm() > 0.0) q.normalize();
  f.R = q.toRotationMatrix();
  f.t = Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return f;
}

Vector3d FromVector(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

std::string Vec(const Vector3d& v) {
  return fmt::format("({}, {}, {})", FormatNumber(v.x()), FormatNumber(v.y()), FormatNumber(v.z()));
}

bool Moving(const urdf::Joint& j) { return j.type != urdf::Joint::FIXED; }
bool Revolute(const urdf::Joint& j) { return j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS; }

const char* TypeName(const urdf::Joint& j) {
  switch (j.type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

// console_bridge prints urdfdom's complaints on stderr; they become the error message instead.
class CapturedErrors final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first.empty()) first = text;
  }
  std::string first;
};

std::mutex& ParserMutex() {
  static std::mutex m;
  return m;
}

// Checks the XML and gives urdfdom text it accepts: a joint whose parent is an undeclared
// `world` link (Drake and Gazebo accept one implicitly) gets that link declared.
std::string PrepareXml(std::string_view text, const std::string& source, std::vector<std::string>& notes) {
  TiXmlDocument doc;
  const std::string owned(text);
  doc.Parse(owned.c_str(), nullptr, TIXML_ENCODING_UTF8);
  if (doc.Error()) {
    throw InputError(source, fmt::format("line {}, column {}", doc.ErrorRow(), doc.ErrorCol()),
                     fmt::format("malformed XML: {} (expected a well-formed URDF document)", doc.ErrorDesc()));
  }
  TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Value()) != "robot") {
    throw InputError(source, robot == nullptr ? "document" : std::string("<") + robot->Value() + ">",
                     "not a URDF robot (expected the root element <robot>)");
  }
  std::set<std::string> links;
  for (TiXmlElement* l = robot->FirstChildElement("link"); l != nullptr; l = l->NextSiblingElement("link")) {
    if (const char* name = l->Attribute("name")) links.insert(name);
  }
  bool world_needed = false;
  // The joints must make a tree. urdfdom finds most breaks itself, but a joint from a link to
  // itself, a link with two parents or a loop it leaves as shared pointers owning each other.
  std::map<std::string, std::string> parent_of;  // child link -> parent link
  for (TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
    const TiXmlElement* parent = j->FirstChildElement("parent");
    const TiXmlElement* child = j->FirstChildElement("child");
    const char* link = parent != nullptr ? parent->Attribute("link") : nullptr;
    const char* child_link = child != nullptr ? child->Attribute("link") : nullptr;
    const char* name = j->Attribute("name");
    const std::string joint = std::string("joint ") + (name != nullptr ? name : "(unnamed)");
    if (link != nullptr && std::string(link) == "world" && links.count("world") == 0) world_needed = true;
    if (link == nullptr || child_link == nullptr) continue;  // urdfdom names what is missing
    if (std::string(link) == child_link) {
      throw InputError(source, joint,
                       fmt::format("<parent> and <child> are both link {} (expected a joint between two links)", link));
    }
    if (!parent_of.emplace(child_link, link).second) {
      throw InputError(source, joint,
                       fmt::format("link {} is already the child of another joint (expected a tree: one parent per "
                                   "link)", child_link));
    }
  }
  for (const auto& [child, parent] : parent_of) {
    std::string at = parent;
    for (std::size_t steps = 0; parent_of.count(at) != 0; ++steps) {
      at = parent_of.at(at);
      if (at == child || steps > parent_of.size()) {
        throw InputError(source, "link " + child,
                         "its joints lead back to it (expected a tree of links, without loops)");
      }
    }
  }
  if (!world_needed) return owned;
  TiXmlElement world("link");
  world.SetAttribute("name", "world");
  robot->InsertBeforeChild(robot->FirstChild(), world);
  notes.emplace_back("link world: declared (joints name it as their parent without declaring it)");
  TiXmlPrinter printer;
  doc.Accept(&printer);
  return printer.CStr();
}

urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& xml, const std::string& source) {
  const std::lock_guard<std::mutex> lock(ParserMutex());
  CapturedErrors errors;
  console_bridge::useOutputHandler(&errors);
  urdf::ModelInterfaceSharedPtr model;
  std::string exception;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    exception = e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    std::string why = !errors.first.empty() ? errors.first : exception;
    if (why.empty()) why = "urdfdom refused it";
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ' || why.back() == '!')) why.pop_back();
    throw InputError(source, "robot", fmt::format("not a valid URDF: {} (expected a URDF urdfdom accepts)", why));
  }
  return model;
}

// The pose of every link in the root frame with every joint at 0.
void LinkFrames(const urdf::Link& link, const Frame& frame, std::map<std::string, Frame>& out) {
  out[link.name] = frame;
  for (const auto& joint : link.child_joints) {
    const auto child = std::find_if(link.child_links.begin(), link.child_links.end(),
                                    [&](const urdf::LinkSharedPtr& l) { return l->name == joint->child_link_name; });
    if (child == link.child_links.end()) continue;
    LinkFrames(**child, frame * FromPose(joint->parent_to_joint_origin_transform), out);
  }
}

// A link and the links fixed to it, with their mass properties in the link's frame.
struct Body {
  std::vector<std::string> links;
  double mass = 0.0;
  Vector3d com = Vector3d::Zero();
  Matrix3d inertia = Matrix3d::Zero();  // about com
};

// Collects `link` and its descendants through fixed joints into `body`; a moving joint other than
// `stop` below it is refused. Returns whether `stop` was met.
bool Collect(const urdf::LinkConstSharedPtr& link, const urdf::ModelInterface& model, const std::string& stop,
             const std::string& source, std::vector<urdf::LinkConstSharedPtr>& out) {
  out.push_back(link);
  bool met = false;
  for (const auto& joint : link->child_joints) {
    if (joint->name == stop) {
      met = true;
      continue;
    }
    if (Moving(*joint)) {
      throw InputError(source, "joint " + joint->name,
                       fmt::format("a {} joint off the two-link chain (on link {}); expected only fixed joints "
                                   "besides the pivot and the elbow",
                                   TypeName(*joint), link->name));
    }
    met = Collect(model.getLink(joint->child_link_name), model, stop, source, out) || met;
  }
  return met;
}

Body MassProperties(const std::vector<urdf::LinkConstSharedPtr>& links, const std::map<std::string, Frame>& frames,
                    const Frame& body_frame) {
  Body b;
  struct Part {
    double m;
    Vector3d c;
    Matrix3d I;
  };
  std::vector<Part> parts;
  const Frame to_body = body_frame.Inverse();
  for (const auto& l : links) {
    b.links.push_back(l->name);
    if (!l->inertial) continue;
    const Frame link_in_body = to_body * frames.at(l->name);
    const Frame inertial = link_in_body * FromPose(l->inertial->origin);
    Matrix3d I;
    const urdf::Inertial& in = *l->inertial;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    parts.push_back({in.mass, inertial.t, inertial.R * I * inertial.R.transpose()});
    b.mass += in.mass;
  }
  if (b.mass > 0.0) {
    for (const Part& p : parts) b.com += p.m * p.c;
    b.com /= b.mass;
  }
  for (const Part& p : parts) {
    const Vector3d d = p.c - b.com;
    b.inertia += p.I + p.m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
  return b;
}

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

void RequireFiniteNumbers(const urdf::ModelInterface& model, const std::string& source) {
  std::vector<urdf::LinkSharedPtr> links;
  model.getLinks(links);
  for (const auto& l : links) {
    if (!l->inertial) continue;
    const urdf::Inertial& in = *l->inertial;
    for (double v : {in.mass, in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz, in.origin.position.x,
                     in.origin.position.y, in.origin.position.z}) {
      if (!std::isfinite(v)) throw InputError(source, "link " + l->name, "<inertial>: a number is not finite");
    }
    if (in.mass < 0.0) {
      throw InputError(source, "link " + l->name,
                       fmt::format("<mass value>: {} kg (expected a mass >= 0)", FormatNumber(in.mass)));
    }
  }
}

}  // namespace

Plane ParsePlane(const std::string& text, const std::string& flag) {
  if (text == "auto") return Plane::kAuto;
  if (text == "yz") return Plane::kYZ;
  if (text == "xz") return Plane::kXZ;
  if (text == "xy") return Plane::kXY;
  throw InputError(flag, "", fmt::format("'{}': expected auto, yz, xz or xy", text));
}

UrdfImport ImportUrdf(const std::string& path, const UrdfImportOptions& options) {
  return ImportUrdfText(io::ReadRegularFile(path, "URDF"), path, options);
}

UrdfImport ImportUrdfText(std::string_view text, const std::string& source, const UrdfImportOptions& o) {
  if (o.pivot_link.empty()) throw InputError("--pivot-link", "", "missing (expected the link that holds the bar)");
  if (o.elbow_joint.empty()) throw InputError("--elbow-joint", "", "missing (expected the actuated elbow joint)");
  if (o.tip_frame && o.tip_point) throw InputError("--tip", "", "give either --tip-frame or --tip, not both");
  if (!o.tip_frame && !o.tip_point) {
    throw InputError("--tip-frame", "", "missing (expected the link at the free gripper, or --tip X,Y,Z)");
  }
  // Names from the URDF go into the model file's provenance, which is UTF-8 YAML.
  yaml::RequireUtf8(text, source, "document");
  yaml::RequireUtf8(o.name, "--name", "");
  UrdfImport out;
  out.urdf_path = source;
  out.urdf_sha256 = io::Sha256Hex(text);
  std::vector<std::string> notes;
  const std::string xml = PrepareXml(text, source, notes);
  const urdf::ModelInterfaceSharedPtr urdf_model = ParseWithUrdfdom(xml, source);
  const urdf::ModelInterface& model = *urdf_model;
  RequireFiniteNumbers(model, source);
  out.robot_name = model.getName();

  // --- the chain: pivot link, pivot joint, elbow, tip --------------------------------------------
  std::vector<urdf::LinkSharedPtr> all_links;
  model.getLinks(all_links);
  const auto link_names = [&] {
    std::vector<std::string> names;
    for (const auto& l : all_links) names.push_back(l->name);
    std::sort(names.begin(), names.end());
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    return list;
  };
  const urdf::LinkConstSharedPtr pivot_link = model.getLink(o.pivot_link);
  if (!pivot_link) {
    throw InputError("--pivot-link", "", fmt::format("'{}': no such link in {} (expected one of {})", o.pivot_link,
                                                     source, link_names()));
  }
  const urdf::JointConstSharedPtr pivot = pivot_link->parent_joint;
  if (!pivot) {
    throw InputError(source, "link " + o.pivot_link,
                     "the root link has no parent joint (expected the pivot link's parent joint to be the revolute "
                     "joint at the bar)");
  }
  if (!Revolute(*pivot)) {
    throw InputError(source, "joint " + pivot->name,
                     fmt::format("the pivot link's parent joint is {} (expected a revolute joint at the bar)",
                                 TypeName(*pivot)));
  }
  out.pivot_joint = pivot->name;
  const urdf::JointConstSharedPtr elbow = model.getJoint(o.elbow_joint);
  if (!elbow) {
    std::string joints;
    for (const auto& l : all_links) {
      if (l->parent_joint && Moving(*l->parent_joint)) joints += (joints.empty() ? "" : ", ") + l->parent_joint->name;
    }
    throw InputError("--elbow-joint", "", fmt::format("'{}': no such joint in {} (its moving joints: {})",
                                                      o.elbow_joint, source, joints));
  }
  if (elbow->name == pivot->name) {
    throw InputError("--elbow-joint", "", fmt::format("'{}' is the pivot link's own parent joint (expected the joint "
                                                      "between link 1 and link 2)", o.elbow_joint));
  }
  if (!Revolute(*elbow)) {
    throw InputError(source, "joint " + elbow->name,
                     fmt::format("the elbow is {} (expected a revolute joint)", TypeName(*elbow)));
  }
  // The moving joints from the tip up to the pivot link: exactly the elbow.
  urdf::LinkConstSharedPtr tip_link;
  if (o.tip_frame) {
    tip_link = model.getLink(*o.tip_frame);
    if (!tip_link) {
      throw InputError("--tip-frame", "", fmt::format("'{}': no such link in {} (expected one of {})", *o.tip_frame,
                                                      source, link_names()));
    }
  } else {
    tip_link = model.getLink(elbow->child_link_name);
  }
  std::vector<std::string> between;
  {
    urdf::LinkConstSharedPtr l = tip_link;
    while (l && l->name != pivot_link->name) {
      if (!l->parent_joint) {
        throw InputError(o.tip_frame ? "--tip-frame" : "--elbow-joint", "",
                         fmt::format("'{}' is not below the pivot link {} in {} (expected the free gripper's link)",
                                     tip_link->name, pivot_link->name, source));
      }
      if (Moving(*l->parent_joint)) between.insert(between.begin(), l->parent_joint->name);
      l = model.getLink(l->parent_joint->parent_link_name);
    }
  }
  if (between.size() != 1) {
    std::string list = pivot->name;
    for (const auto& j : between) list += ", " + j;
    throw InputError(source, "joint " + (between.empty() ? pivot->name : between.back()),
                     fmt::format("{} moving joints between the pivot link {} and the tip {} ({}); expected two "
                                 "revolute joints, the pivot and the elbow",
                                 between.size() + 1, pivot_link->name, tip_link->name, list));
  }
  if (between.front() != elbow->name) {
    throw InputError("--elbow-joint", "", fmt::format("'{}' is not on the chain from {} to {} (the joint there is {})",
                                                      elbow->name, pivot_link->name, tip_link->name, between.front()));
  }

  // --- frames and bodies ----------------------------------------------------------------------------
  std::map<std::string, Frame> frames;
  LinkFrames(*model.getRoot(), Frame{}, frames);
  std::vector<urdf::LinkConstSharedPtr> body1_links, body2_links;
  Collect(pivot_link, model, elbow->name, source, body1_links);
  const urdf::LinkConstSharedPtr elbow_child = model.getLink(elbow->child_link_name);
  Collect(elbow_child, model, "", source, body2_links);
  const Frame f1 = frames.at(pivot_link->name);       // link 1 frame (the pivot joint frame)
  const Frame f2 = frames.at(elbow_child->name);      // link 2 frame (the elbow joint frame), q = 0
  const Frame f21 = f1.Inverse() * f2;                // link 2 in link 1, at q2 = 0
  const Body b1 = MassProperties(body1_links, frames, f1);
  const Body b2 = MassProperties(body2_links, frames, f2);
  for (const auto& l : all_links) {
    const bool in1 = std::find(b1.links.begin(), b1.links.end(), l->name) != b1.links.end();
    const bool in2 = std::find(b2.links.begin(), b2.links.end(), l->name) != b2.links.end();
    if (!in1 && !in2) out.ignored.push_back(l->name);
  }
  std::sort(out.ignored.begin(), out.ignored.end());

  // --- the plane ------------------------------------------------------------------------------------
  const Vector3d axis1 = FromVector(pivot->axis);
  const Vector3d axis2 = FromVector(elbow->axis);
  if (!(axis1.norm() > 0.0)) throw InputError(source, "joint " + pivot->name, "<axis xyz> is zero (expected the hinge axis)");
  if (!(axis2.norm() > 0.0)) throw InputError(source, "joint " + elbow->name, "<axis xyz> is zero (expected the hinge axis)");
  const Vector3d n = axis1.normalized();                       // in link 1's frame
  const Vector3d a2 = (f21.R * axis2).normalized();             // elbow axis in link 1's frame
  const Vector3d n_root = f1.R * n;
  const Vector3d a2_root = f1.R * a2;
  constexpr double kAxisTolerance = 1e-6;  // rad: a SolidWorks export's 1.5708 for pi/2 is 3.7e-6 off
  if (o.plane != Plane::kAuto) {
    const Vector3d e = o.plane == Plane::kYZ ? Vector3d::UnitX() : o.plane == Plane::kXZ ? Vector3d::UnitY() : Vector3d::UnitZ();
    const char* name = o.plane == Plane::kYZ ? "yz" : o.plane == Plane::kXZ ? "xz" : "xy";
    const char* along = o.plane == Plane::kYZ ? "x" : o.plane == Plane::kXZ ? "y" : "z";
    for (const auto& [joint, a] : {std::pair<std::string, Vector3d>{pivot->name, n_root}, {elbow->name, a2_root}}) {
      if (a.cross(e).norm() > 1e-4) {
        throw InputError(source, "joint " + joint,
                         fmt::format("<axis> is {} in the root frame, not normal to the {} plane (expected along "
                                     "+-{})", Vec(a), name, along));
      }
    }
  }
  if (n.cross(a2).norm() > 1e-4) {
    throw InputError(source, "joint " + elbow->name,
                     fmt::format("<axis> is {} in the root frame, not parallel to the pivot's {}: the chain is not "
                                 "planar (expected parallel hinge axes)", Vec(a2_root), Vec(n_root)));
  }
  out.theta2_sign = n.dot(a2) > 0.0 ? 1.0 : -1.0;
  out.normal = n_root;
  const auto close = [&](const Vector3d& e) { return n_root.cross(e).norm() <= 1e-4; };
  out.plane = close(Vector3d::UnitX()) ? "yz" : close(Vector3d::UnitY()) ? "xz" : close(Vector3d::UnitZ()) ? "xy"
                                                                                 : "normal " + Vec(n_root);
  // Gravity is −z of the root frame; in link 1's frame at q = 0:
  const Vector3d down = f1.R.transpose() * Vector3d(0.0, 0.0, -1.0);
  const double tilt = std::asin(std::min(1.0, std::abs(down.dot(n))));
  if (tilt > kAxisTolerance * 100) {
    throw InputError(source, "joint " + pivot->name,
                     fmt::format("the plane normal to its axis {} is tilted {} deg from the vertical (gravity is -z "
                                 "of the root frame; expected a vertical plane)",
                                 Vec(n_root), FormatNumber(tilt * 180.0 / M_PI)));
  }
  const Vector3d up = -(down - down.dot(n) * n).normalized();
  const Vector3d right = up.cross(n);  // (right, up, n) right-handed: CCW about n is positive
  const auto planar = [&](const Vector3d& v) { return Eigen::Vector2d(v.dot(right), v.dot(up)); };
  const auto from_down = [](const Eigen::Vector2d& v) { return std::atan2(v.x(), -v.y()); };

  // --- link 1: pivot (origin of its frame) to elbow ------------------------------------------------
  const Eigen::Vector2d elbow_2d = planar(f21.t);
  out.link1.links = b1.links;
  out.link1.mass = b1.mass;
  out.link1.length = elbow_2d.norm();
  if (!(out.link1.length > 1e-9)) {
    throw InputError(source, "joint " + elbow->name,
                     "<origin> puts the elbow on the pivot's axis (expected link 1 to have a length in the plane)");
  }
  const Eigen::Vector2d u1 = elbow_2d / out.link1.length;
  const Eigen::Vector2d p1(-u1.y(), u1.x());
  const Eigen::Vector2d c1 = planar(b1.com);
  out.link1.lc = c1.dot(u1);
  out.link1.com_offset = c1.dot(p1);
  out.link1.com_normal = b1.com.dot(n);
  out.link1.inertia = n.dot(b1.inertia * n);
  out.theta1_offset = from_down(elbow_2d);

  // --- link 2: elbow to tip, in link 1's frame at q2 = 0 ---------------------------------------------
  Vector3d tip_in_2 = Vector3d::Zero();
  if (o.tip_frame) {
    tip_in_2 = (f2.Inverse() * frames.at(tip_link->name)).t;
    out.tip = tip_link->name;
  } else {
    tip_in_2 = *o.tip_point;
    if (!tip_in_2.allFinite()) throw InputError("--tip", "", "expected finite numbers X,Y,Z in m");
    out.tip = fmt::format("point {},{},{} m in link {}", FormatNumber(tip_in_2.x()), FormatNumber(tip_in_2.y()),
                          FormatNumber(tip_in_2.z()), elbow_child->name);
  }
  const Eigen::Vector2d tip_2d = planar(f21.R * tip_in_2);
  out.link2.links = b2.links;
  out.link2.mass = b2.mass;
  out.link2.length = tip_2d.norm();
  if (!(out.link2.length > 1e-9)) {
    throw InputError(o.tip_frame ? "--tip-frame" : "--tip", "",
                     fmt::format("'{}' lies on the elbow's axis (expected the free gripper, away from the elbow)",
                                 out.tip));
  }
  const Eigen::Vector2d u2 = tip_2d / out.link2.length;
  const Eigen::Vector2d p2(-u2.y(), u2.x());
  const Eigen::Vector2d c2 = planar(f21.R * b2.com);
  out.link2.lc = c2.dot(u2);
  out.link2.com_offset = c2.dot(p2);
  out.link2.com_normal = (f21.R * b2.com).dot(n);
  const Vector3d n2 = f21.R.transpose() * n;
  out.link2.inertia = n2.dot(b2.inertia * n2);
  out.theta2_offset = WrapAngle(from_down(tip_2d) - out.theta1_offset);

  // --- parameters -----------------------------------------------------------------------------------
  model::RobotModel& m = out.model;
  model::Parameters& p = m.parameters;
  p.m1 = out.link1.mass;
  p.m2 = out.link2.mass;
  p.I1 = out.link1.inertia;
  p.I2 = out.link2.inertia;
  p.l1 = out.link1.length;
  p.l2 = out.link2.length;
  p.lc1 = out.link1.lc;
  p.lc2 = out.link2.lc;
  // Equal links computed through different transforms differ in the last bits; brachio's laws
  // need l1 = l2 (docs/conventions.md), so a difference of rounding is rounding.
  const bool equal_lengths = std::abs(p.l1 - p.l2) <= 1e-12 * p.l1 && p.l1 != p.l2;
  if (equal_lengths) p.l2 = p.l1;
  const auto src = [&](const std::string& field, const std::string& where) { out.sources.emplace_back(field, where); };
  src("m1, I1, lc1", "link " + b1.links.front() + (b1.links.size() > 1 ? " with its fixed links" : ""));
  src("m2, I2, lc2", "link " + b2.links.front() + (b2.links.size() > 1 ? " with its fixed links" : ""));
  src("l1", "joint " + pivot->name + " to joint " + elbow->name);
  src("l2", "joint " + elbow->name + " to " + out.tip +
                (equal_lengths ? fmt::format(" (equal to l1 but for {:.1e} m of rounding)", std::abs(out.link1.length - out.link2.length))
                               : std::string()));
  const auto friction = [&](const char* field, double& value, const std::optional<double>& flag, const char* flag_name,
                            const urdf::JointConstSharedPtr& joint, bool damping, double model::Parameters::*base) {
    if (flag) {
      value = *flag;
      src(field, flag_name);
    } else if (joint->dynamics && (damping ? joint->dynamics->damping : joint->dynamics->friction) != 0.0) {
      value = damping ? joint->dynamics->damping : joint->dynamics->friction;
      src(field, fmt::format("<dynamics {}> of joint {}", damping ? "damping" : "friction", joint->name));
    } else if (o.base) {
      value = o.base->parameters.*base;
      src(field, "base model " + o.base->name);
    } else {
      value = 0.0;
      src(field, fmt::format("0: joint {} has no <dynamics {}>", joint->name, damping ? "damping" : "friction"));
    }
  };
  friction("d1", p.d1, o.d1, "--damping", pivot, true, &model::Parameters::d1);
  friction("d2", p.d2, o.d2, "--damping", elbow, true, &model::Parameters::d2);
  friction("c1", p.c1, o.c1, "--friction", pivot, false, &model::Parameters::c1);
  friction("c2", p.c2, o.c2, "--friction", elbow, false, &model::Parameters::c2);
  if (o.K) {
    p.K = *o.K;
    src("K", "--torque-constant");
  } else if (o.base) {
    p.K = o.base->parameters.K;
    src("K", "base model " + o.base->name);
  } else {
    p.K = 1.0;
    src("K", "1 N*m/V: a torque-controlled motor (the command is the torque in N*m)");
  }
  p.g = o.base ? o.base->parameters.g : 9.81;
  src("g", o.base ? "base model " + o.base->name : std::string("9.81 m/s^2 (project convention)"));

  // --- limits ---------------------------------------------------------------------------------------
  model::Limits& lim = m.limits;
  const auto no_limit = [&](const char* field, const char* what) {
    throw InputError(source, "joint " + elbow->name,
                     fmt::format("no <limit {}> for limits.{} (expected one, or --base MODEL to take it from)", what,
                                 field));
  };
  if (elbow->limits && elbow->limits->effort > 0.0) {
    lim.voltage = elbow->limits->effort / p.K;
    src("limits.voltage", fmt::format("<limit effort> {} N*m of joint {} / K", FormatNumber(elbow->limits->effort), elbow->name));
  } else if (o.base) {
    lim.voltage = o.base->limits.voltage;
    src("limits.voltage", "base model " + o.base->name);
  } else {
    no_limit("voltage", "effort");
  }
  if (elbow->limits && elbow->limits->velocity > 0.0) {
    lim.elbow_speed = elbow->limits->velocity;
    src("limits.elbow_speed", "<limit velocity> of joint " + elbow->name);
  } else if (o.base) {
    lim.elbow_speed = o.base->limits.elbow_speed;
    src("limits.elbow_speed", "base model " + o.base->name);
  } else {
    no_limit("elbow_speed", "velocity");
  }
  if (elbow->type == urdf::Joint::REVOLUTE && elbow->limits && elbow->limits->upper > elbow->limits->lower) {
    const double a = out.theta2_sign * elbow->limits->lower + out.theta2_offset;
    const double b = out.theta2_sign * elbow->limits->upper + out.theta2_offset;
    const double lo = std::min(a, b), hi = std::max(a, b);
    if (!(lo < 0.0 && hi > 0.0)) {
      throw InputError(source, "joint " + elbow->name,
                       fmt::format("<limit lower upper> gives theta2 in [{}, {}] rad (expected a range around the "
                                   "straight arm, theta2 = 0)", FormatNumber(lo), FormatNumber(hi)));
    }
    lim.theta2 = std::min({-lo, hi, M_PI});
    src("limits.theta2", "<limit lower upper> of joint " + elbow->name + " (the smaller side)");
  } else if (o.base) {
    lim.theta2 = o.base->limits.theta2;
    src("limits.theta2", "base model " + o.base->name);
  } else {
    lim.theta2 = M_PI;
    src("limits.theta2", "pi: joint " + elbow->name + " has no position limits");
  }

  // --- what the reduction leaves out ------------------------------------------------------------------
  const double o1 = out.link1.com_offset, o2 = out.link2.com_offset;
  out.offset_gravity_torque = p.g * (p.m1 * std::abs(o1) + p.m2 * std::abs(o2));
  const double gravity_scale = p.g * (p.m1 * std::abs(p.lc1) + p.m2 * (p.l1 + std::abs(p.lc2)));
  out.offset_gravity_fraction = gravity_scale > 0.0 ? out.offset_gravity_torque / gravity_scale : 0.0;
  // max over θ2 of |(lc2, o2)| cos(θ2 + β2) − lc2 cos θ2 is |(lc2, o2) − (lc2, 0)| = |o2|.
  out.offset_coupling_fraction = p.lc2 != 0.0 ? std::abs(o2) / std::abs(p.lc2) : 0.0;

  m.name = o.name.empty() ? out.robot_name : o.name;
  m.source = source;
  m.description = fmt::format("{} imported from its URDF (pivot link {}, elbow joint {}, tip {}): masses, inertias "
                              "and centres of mass of the planar two-link reduction",
                              out.robot_name, o.pivot_link, o.elbow_joint, out.tip);
  auto& prov = m.provenance;
  prov.emplace_back("urdf", source);
  prov.emplace_back("urdf_sha256", out.urdf_sha256);
  prov.emplace_back("robot", out.robot_name);
  prov.emplace_back("pivot", fmt::format("link {}, joint {}", o.pivot_link, pivot->name));
  prov.emplace_back("elbow", "joint " + elbow->name);
  prov.emplace_back("tip", out.tip);
  prov.emplace_back("plane", out.plane);
  prov.emplace_back("link1", fmt::format("{} ({} kg)", fmt::join(b1.links, " + "), FormatNumber(b1.mass)));
  prov.emplace_back("link2", fmt::format("{} ({} kg)", fmt::join(b2.links, " + "), FormatNumber(b2.mass)));
  prov.emplace_back("angles", fmt::format("theta1 = q({}) {} {:.6f} rad; theta2 = {}q({}) {} {:.6f} rad", pivot->name,
                                          out.theta1_offset < 0 ? "-" : "+", std::abs(out.theta1_offset),
                                          out.theta2_sign < 0 ? "-" : "", elbow->name,
                                          out.theta2_offset < 0 ? "-" : "+", std::abs(out.theta2_offset)));
  prov.emplace_back("com_offsets",
                    fmt::format("{:.6f} m (link 1), {:.6f} m (link 2) perpendicular to the link axes, not modelled: "
                                "up to {:.4f} N*m of gravity torque ({:.2f} % of the largest)",
                                o1, o2, out.offset_gravity_torque, 100.0 * out.offset_gravity_fraction));
  for (const auto& [field, where] : out.sources) {
    if (field.rfind("limits.", 0) == 0 || field.size() <= 2) prov.emplace_back("source " + field, where);
  }
  for (const auto& note : notes) prov.emplace_back("note", note);
  prov.emplace_back("tool", fmt::format("brachio {}", Version()));
  if (!o.command_line.empty()) prov.emplace_back("command", o.command_line);
  // Keys must be unique: number repeated ones ("note 2").
  std::map<std::string, int> count;
  for (auto& [key, value] : prov) {
    if (++count[key] > 1) key += " " + std::to_string(count[key]);
  }

  try {
    model::Validate(p, source);
    model::Validate(lim, source);
  } catch (const InputError& e) {
    throw InputError(source, "reduced model " + e.field(), e.message());
  }
  return out;
}

}  // namespace brachio::interop
