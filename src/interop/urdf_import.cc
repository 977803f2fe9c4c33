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
#include "brachio/model/dynamics.h"
#include "common/yaml_io.h"
#include "interop/urdf_import_internal.h"

namespace brachio::interop::internal {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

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

// The links' names, sorted and comma-separated: the choices a bad --pivot-link or --tip-frame lists.
std::string LinkNameList(const urdf::ModelInterface& model) {
  std::vector<urdf::LinkSharedPtr> all_links;
  model.getLinks(all_links);
  std::vector<std::string> names;
  for (const auto& l : all_links) names.push_back(l->name);
  std::sort(names.begin(), names.end());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

// The two-link chain in the URDF.
struct Chain {
  urdf::LinkConstSharedPtr pivot_link;   // link 1, the arm holding the bar
  urdf::JointConstSharedPtr pivot;       // its parent joint, joint 1
  urdf::JointConstSharedPtr elbow;       // joint 2
  urdf::LinkConstSharedPtr elbow_child;  // link 2
  urdf::LinkConstSharedPtr tip_link;     // the --tip-frame link, or link 2
};

// The checks on the options that need no URDF; throws InputError(flag).
void RequireChainOptions(const UrdfImportOptions& o) {
  if (o.pivot_link.empty()) throw InputError("--pivot-link", "", "missing (expected the link that holds the bar)");
  if (o.elbow_joint.empty()) throw InputError("--elbow-joint", "", "missing (expected the actuated elbow joint)");
  if (o.tip_frame && o.tip_point) throw InputError("--tip", "", "give either --tip-frame or --tip, not both");
  if (!o.tip_frame && !o.tip_point) {
    throw InputError("--tip-frame", "", "missing (expected the link at the free gripper, or --tip X,Y,Z)");
  }
}

// Finds the pivot link and its parent joint, which must be revolute.
void FindPivot(const urdf::ModelInterface& model, const UrdfImportOptions& o, const std::string& source, Chain& c) {
  c.pivot_link = model.getLink(o.pivot_link);
  if (!c.pivot_link) {
    throw InputError("--pivot-link", "", fmt::format("'{}': no such link in {} (expected one of {})", o.pivot_link,
                                                     source, LinkNameList(model)));
  }
  c.pivot = c.pivot_link->parent_joint;
  if (!c.pivot) {
    throw InputError(source, "link " + o.pivot_link,
                     "the root link has no parent joint (expected the pivot link's parent joint to be the revolute "
                     "joint at the bar)");
  }
  if (!Revolute(*c.pivot)) {
    throw InputError(source, "joint " + c.pivot->name,
                     fmt::format("the pivot link's parent joint is {} (expected a revolute joint at the bar)",
                                 TypeName(*c.pivot)));
  }
}

// Finds the elbow joint, which must be revolute and other than the pivot.
void FindElbow(const urdf::ModelInterface& model, const UrdfImportOptions& o, const std::string& source, Chain& c) {
  c.elbow = model.getJoint(o.elbow_joint);
  if (!c.elbow) {
    std::vector<urdf::LinkSharedPtr> all_links;
    model.getLinks(all_links);
    std::string joints;
    for (const auto& l : all_links) {
      if (l->parent_joint && Moving(*l->parent_joint)) joints += (joints.empty() ? "" : ", ") + l->parent_joint->name;
    }
    throw InputError("--elbow-joint", "", fmt::format("'{}': no such joint in {} (its moving joints: {})",
                                                      o.elbow_joint, source, joints));
  }
  if (c.elbow->name == c.pivot->name) {
    throw InputError("--elbow-joint", "", fmt::format("'{}' is the pivot link's own parent joint (expected the joint "
                                                      "between link 1 and link 2)", o.elbow_joint));
  }
  if (!Revolute(*c.elbow)) {
    throw InputError(source, "joint " + c.elbow->name,
                     fmt::format("the elbow is {} (expected a revolute joint)", TypeName(*c.elbow)));
  }
}

// Finds the tip link and checks that the only moving joint from it up to the pivot link is the elbow.
void FindTipLink(const urdf::ModelInterface& model, const UrdfImportOptions& o, const std::string& source, Chain& c) {
  if (o.tip_frame) {
    c.tip_link = model.getLink(*o.tip_frame);
    if (!c.tip_link) {
      throw InputError("--tip-frame", "", fmt::format("'{}': no such link in {} (expected one of {})", *o.tip_frame,
                                                      source, LinkNameList(model)));
    }
  } else {
    c.tip_link = model.getLink(c.elbow->child_link_name);
  }
  std::vector<std::string> between;
  for (urdf::LinkConstSharedPtr l = c.tip_link; l && l->name != c.pivot_link->name;) {
    if (!l->parent_joint) {
      throw InputError(o.tip_frame ? "--tip-frame" : "--elbow-joint", "",
                       fmt::format("'{}' is not below the pivot link {} in {} (expected the free gripper's link)",
                                   c.tip_link->name, c.pivot_link->name, source));
    }
    if (Moving(*l->parent_joint)) between.insert(between.begin(), l->parent_joint->name);
    l = model.getLink(l->parent_joint->parent_link_name);
  }
  if (between.size() != 1) {
    std::string list = c.pivot->name;
    for (const auto& j : between) list += ", " + j;
    throw InputError(source, "joint " + (between.empty() ? c.pivot->name : between.back()),
                     fmt::format("{} moving joints between the pivot link {} and the tip {} ({}); expected two "
                                 "revolute joints, the pivot and the elbow",
                                 between.size() + 1, c.pivot_link->name, c.tip_link->name, list));
  }
  if (between.front() != c.elbow->name) {
    throw InputError("--elbow-joint", "", fmt::format("'{}' is not on the chain from {} to {} (the joint there is {})",
                                                      c.elbow->name, c.pivot_link->name, c.tip_link->name,
                                                      between.front()));
  }
}

// The chain from the pivot link through the elbow to the tip; throws InputError naming what is wrong.
Chain FindChain(const urdf::ModelInterface& model, const UrdfImportOptions& o, const std::string& source) {
  Chain c;
  FindPivot(model, o, source, c);
  FindElbow(model, o, source, c);
  FindTipLink(model, o, source, c);
  c.elbow_child = model.getLink(c.elbow->child_link_name);
  return c;
}

// The chain's two bodies (each moving link with the links fixed to it) and their frames at q = 0.
struct ChainBodies {
  std::map<std::string, Frame> frames;  // every link in the root frame
  Frame link1;       // link 1 frame (the pivot joint frame)
  Frame link2;       // link 2 frame (the elbow joint frame), q = 0
  Frame link2_in_1;  // link 2 in link 1, at q2 = 0
  Body body1, body2;
};

// The links with their frames at q = 0 and their <inertial>, as MergeFixedLinks takes them.
std::vector<LinkInertial> Inertials(const std::vector<urdf::LinkConstSharedPtr>& links,
                                    const std::map<std::string, Frame>& frames) {
  std::vector<LinkInertial> out;
  for (const auto& l : links) {
    LinkInertial li;
    li.link = l->name;
    li.frame = frames.at(l->name);
    if (l->inertial) {
      const urdf::Inertial& in = *l->inertial;
      li.has_inertial = true;
      li.mass = in.mass;
      li.origin = FromPose(in.origin);
      li.inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    }
    out.push_back(li);
  }
  return out;
}

// Merges the links fixed to link 1 and to link 2 into them; throws InputError for a moving joint
// off the chain.
ChainBodies MergeChainBodies(const urdf::ModelInterface& model, const Chain& c, const std::string& source) {
  ChainBodies b;
  LinkFrames(*model.getRoot(), Frame{}, b.frames);
  std::vector<urdf::LinkConstSharedPtr> body1_links, body2_links;
  Collect(c.pivot_link, model, c.elbow->name, source, body1_links);
  Collect(c.elbow_child, model, "", source, body2_links);
  b.link1 = b.frames.at(c.pivot_link->name);
  b.link2 = b.frames.at(c.elbow_child->name);
  b.link2_in_1 = b.link1.Inverse() * b.link2;
  b.body1 = MergeFixedLinks(Inertials(body1_links, b.frames), b.link1);
  b.body2 = MergeFixedLinks(Inertials(body2_links, b.frames), b.link2);
  return b;
}

// The links in neither body (the ancestors of the pivot link), sorted.
std::vector<std::string> IgnoredLinks(const urdf::ModelInterface& model, const ChainBodies& b) {
  std::vector<urdf::LinkSharedPtr> all_links;
  model.getLinks(all_links);
  std::vector<std::string> ignored;
  for (const auto& l : all_links) {
    const bool in1 = std::find(b.body1.links.begin(), b.body1.links.end(), l->name) != b.body1.links.end();
    const bool in2 = std::find(b.body2.links.begin(), b.body2.links.end(), l->name) != b.body2.links.end();
    if (!in1 && !in2) ignored.push_back(l->name);
  }
  std::sort(ignored.begin(), ignored.end());
  return ignored;
}

// The free gripper: where it is in link 2's frame (m) and how the provenance names it.
struct Tip {
  Vector3d in_link2 = Vector3d::Zero();
  std::string name;  // the tip frame's name or "point x,y,z m in link L"
  std::string flag;  // the option that gave it, for messages
};

// The tip from --tip-frame or --tip; throws InputError("--tip") for a point that is not finite.
Tip LocateTip(const UrdfImportOptions& o, const Chain& c, const ChainBodies& b) {
  Tip tip;
  tip.flag = o.tip_frame ? "--tip-frame" : "--tip";
  if (o.tip_frame) {
    tip.in_link2 = (b.link2.Inverse() * b.frames.at(c.tip_link->name)).t;
    tip.name = c.tip_link->name;
  } else {
    tip.in_link2 = *o.tip_point;
    if (!tip.in_link2.allFinite()) throw InputError("--tip", "", "expected finite numbers X,Y,Z in m");
    tip.name = fmt::format("point {},{},{} m in link {}", FormatNumber(tip.in_link2.x()),
                           FormatNumber(tip.in_link2.y()), FormatNumber(tip.in_link2.z()), c.elbow_child->name);
  }
  return tip;
}

using Sources = std::vector<std::pair<std::string, std::string>>;

// One friction coefficient (damping or Coulomb) of `joint`: the flag, else the joint's
// `<dynamics>`, else the base model, else 0; records where it came from in `sources`.
double TakeFriction(const char* field, const std::optional<double>& flag, const char* flag_name,
                    const urdf::Joint& joint, bool damping, double model::Parameters::*base,
                    const UrdfImportOptions& o, Sources& sources) {
  if (flag) {
    sources.emplace_back(field, flag_name);
    return *flag;
  }
  if (joint.dynamics && (damping ? joint.dynamics->damping : joint.dynamics->friction) != 0.0) {
    sources.emplace_back(field, fmt::format("<dynamics {}> of joint {}", damping ? "damping" : "friction", joint.name));
    return damping ? joint.dynamics->damping : joint.dynamics->friction;
  }
  if (o.base) {
    sources.emplace_back(field, "base model " + o.base->name);
    return o.base->parameters.*base;
  }
  sources.emplace_back(field,
                       fmt::format("0: joint {} has no <dynamics {}>", joint.name, damping ? "damping" : "friction"));
  return 0.0;
}

// A pivot's link fields from its two reduced links; the centres of mass off the axes only when
// they are modelled.
void SetLinks(const ReducedLink& link1, const ReducedLink& link2, bool com_offsets, model::Parameters& p) {
  p.m1 = link1.mass;
  p.m2 = link2.mass;
  p.I1 = link1.inertia;
  p.I2 = link2.inertia;
  p.l1 = link1.length;
  p.l2 = link2.length;
  p.lc1 = link1.lc;
  p.lc2 = link2.lc;
  p.e1 = com_offsets ? link1.com_offset : 0.0;
  p.e2 = com_offsets ? link2.com_offset : 0.0;
}

// The model's parameters from the reduced links, the joints' friction, the options and the base
// model, each with its source.
void SetParameters(const Chain& c, const UrdfImportOptions& o, UrdfImport& out) {
  model::Parameters& p = out.model.parameters;
  Sources& sources = out.sources;
  SetLinks(out.link1, out.link2, o.model_com_offsets, p);
  // Equal links computed through different transforms differ in the last bits; brachio's laws
  // need l1 = l2 (docs/conventions.md), so a difference of rounding is rounding.
  const bool equal_lengths = std::abs(p.l1 - p.l2) <= 1e-12 * p.l1 && p.l1 != p.l2;
  if (equal_lengths) p.l2 = p.l1;
  const auto with_fixed = [](const ReducedLink& l) {
    return "link " + l.links.front() + (l.links.size() > 1 ? " with its fixed links" : "");
  };
  sources.emplace_back("m1, I1, lc1", with_fixed(out.link1));
  sources.emplace_back("m2, I2, lc2", with_fixed(out.link2));
  sources.emplace_back("l1", "joint " + c.pivot->name + " to joint " + c.elbow->name);
  sources.emplace_back("l2", "joint " + c.elbow->name + " to " + out.tip +
                                 (equal_lengths ? fmt::format(" (equal to l1 but for {:.1e} m of rounding)",
                                                              std::abs(out.link1.length - out.link2.length))
                                                : std::string()));
  p.d1 = TakeFriction("d1", o.d1, "--damping", *c.pivot, true, &model::Parameters::d1, o, sources);
  p.d2 = TakeFriction("d2", o.d2, "--damping", *c.elbow, true, &model::Parameters::d2, o, sources);
  p.c1 = TakeFriction("c1", o.c1, "--friction", *c.pivot, false, &model::Parameters::c1, o, sources);
  p.c2 = TakeFriction("c2", o.c2, "--friction", *c.elbow, false, &model::Parameters::c2, o, sources);
  if (o.K) {
    p.K = *o.K;
    sources.emplace_back("K", "--torque-constant");
  } else if (o.base) {
    p.K = o.base->parameters.K;
    sources.emplace_back("K", "base model " + o.base->name);
  } else {
    p.K = 1.0;
    sources.emplace_back("K", "1 N*m/V: a torque-controlled motor (the command is the torque in N*m)");
  }
  p.g = o.base ? o.base->parameters.g : 9.81;
  sources.emplace_back("g", o.base ? "base model " + o.base->name : std::string("9.81 m/s^2 (project convention)"));
}

// With both_arms: pivot_b from the other pivot's links, the joints' friction, K and g as for the
// first pivot (the tip has no joint of its own in the URDF: its gripper on the bar is taken to
// grip as the first arm's does), and how far it is from Flipped(parameters).
void SetPivotB(const UrdfImportOptions& o, UrdfImport& out) {
  const model::Parameters& a = out.model.parameters;
  model::Parameters b = a;
  SetLinks(out.pivot_b_link1, out.pivot_b_link2, o.model_com_offsets, b);
  const model::Parameters flipped = model::Flipped(a);
  for (const model::ParameterField& f : model::kParameterFields) {
    const double x = b.*f.member, y = flipped.*f.member;
    const double scale = std::max(std::abs(x), std::abs(y));
    const double relative = scale > 0.0 ? std::abs(x - y) / scale : 0.0;
    if (relative > out.flipped_difference) {
      out.flipped_difference = relative;
      out.flipped_difference_field = f.name;
    }
  }
  // The offsets the model leaves out, as Flipped would have them: the axis reverses.
  const double mine[2] = {out.pivot_b_link1.com_offset, out.pivot_b_link2.com_offset};
  const double flipped_offset[2] = {-out.link2.com_offset, -out.link1.com_offset};
  for (int i = 0; i < 2; ++i) {
    const double scale = std::max(std::abs(mine[i]), std::abs(flipped_offset[i]));
    const double relative = scale > 0.0 ? std::abs(mine[i] - flipped_offset[i]) / scale : 0.0;
    if (relative > out.flipped_difference) {
      out.flipped_difference = relative;
      out.flipped_difference_field = i == 0 ? "com offset of link 1" : "com offset of link 2";
    }
  }
  // The same lengths through other transforms differ in the last bits; the pivots' lengths are
  // exchanged (ValidatePivotPair), so a difference of rounding is rounding.
  const auto rounding = [](double x, double y) { return std::abs(x - y) <= 1e-12 * std::abs(y); };
  if (rounding(b.l1, a.l2)) b.l1 = a.l2;
  if (rounding(b.l2, a.l1)) b.l2 = a.l1;
  out.model.pivot_b = b;
}

// The model's limits from the elbow's `<limit>`, else the base model; throws InputError for a
// voltage or speed limit neither gives, or a position range that does not contain theta2 = 0.
void SetLimits(const urdf::Joint& elbow, const UrdfImportOptions& o, const std::string& source, UrdfImport& out) {
  model::Limits& lim = out.model.limits;
  Sources& sources = out.sources;
  const auto no_limit = [&](const char* field, const char* what) {
    throw InputError(source, "joint " + elbow.name,
                     fmt::format("no <limit {}> for limits.{} (expected one, or --base MODEL to take it from)", what,
                                 field));
  };
  if (elbow.limits && elbow.limits->effort > 0.0) {
    lim.voltage = elbow.limits->effort / out.model.parameters.K;
    sources.emplace_back("limits.voltage", fmt::format("<limit effort> {} N*m of joint {} / K",
                                                       FormatNumber(elbow.limits->effort), elbow.name));
  } else if (o.base) {
    lim.voltage = o.base->limits.voltage;
    sources.emplace_back("limits.voltage", "base model " + o.base->name);
  } else {
    no_limit("voltage", "effort");
  }
  if (elbow.limits && elbow.limits->velocity > 0.0) {
    lim.elbow_speed = elbow.limits->velocity;
    sources.emplace_back("limits.elbow_speed", "<limit velocity> of joint " + elbow.name);
  } else if (o.base) {
    lim.elbow_speed = o.base->limits.elbow_speed;
    sources.emplace_back("limits.elbow_speed", "base model " + o.base->name);
  } else {
    no_limit("elbow_speed", "velocity");
  }
  if (elbow.type == urdf::Joint::REVOLUTE && elbow.limits && elbow.limits->upper > elbow.limits->lower) {
    const double a = out.theta2_sign * elbow.limits->lower + out.theta2_offset;
    const double b = out.theta2_sign * elbow.limits->upper + out.theta2_offset;
    const double lo = std::min(a, b), hi = std::max(a, b);
    if (!(lo < 0.0 && hi > 0.0)) {
      throw InputError(source, "joint " + elbow.name,
                       fmt::format("<limit lower upper> gives theta2 in [{}, {}] rad (expected a range around the "
                                   "straight arm, theta2 = 0)", FormatNumber(lo), FormatNumber(hi)));
    }
    lim.theta2 = std::min({-lo, hi, M_PI});
    sources.emplace_back("limits.theta2", "<limit lower upper> of joint " + elbow.name + " (the smaller side)");
  } else if (o.base) {
    lim.theta2 = o.base->limits.theta2;
    sources.emplace_back("limits.theta2", "base model " + o.base->name);
  } else {
    lim.theta2 = M_PI;
    sources.emplace_back("limits.theta2", "pi: joint " + elbow.name + " has no position limits");
  }
}

// What the reduction leaves out: the gravity torque of the centres of mass off the link axes,
// absolute and relative, and the relative error of the coupling term.
void MeasureLeftOutOffsets(UrdfImport& out) {
  const model::Parameters& p = out.model.parameters;
  // What the model has of each offset is not left out.
  const double o1 = out.link1.com_offset - p.e1, o2 = out.link2.com_offset - p.e2;
  out.offset_gravity_torque = p.g * (p.m1 * std::abs(o1) + p.m2 * std::abs(o2));
  const double gravity_scale = p.g * (p.m1 * std::abs(p.lc1) + p.m2 * (p.l1 + std::abs(p.lc2)));
  out.offset_gravity_fraction = gravity_scale > 0.0 ? out.offset_gravity_torque / gravity_scale : 0.0;
  // max over θ2 of |(lc2, o2)| cos(θ2 + β2) − lc2 cos θ2 is |(lc2, o2) − (lc2, 0)| = |o2|.
  out.offset_coupling_fraction = p.lc2 != 0.0 ? std::abs(o2) / std::abs(p.lc2) : 0.0;
}

// The model's name, source, description and provenance: the URDF, the chain, the reduction's
// angles and offsets, every source of a parameter or limit, the notes, the tool and command.
void WriteProvenance(const Chain& c, const UrdfImportOptions& o, const std::string& source,
                     const std::vector<std::string>& notes, UrdfImport& out) {
  model::RobotModel& m = out.model;
  m.name = o.name.empty() ? out.robot_name : o.name;
  m.source = source;
  m.description = fmt::format("{} imported from its URDF (pivot link {}, elbow joint {}, tip {}): masses, inertias "
                              "and centres of mass of the planar two-link reduction",
                              out.robot_name, o.pivot_link, o.elbow_joint, out.tip);
  auto& prov = m.provenance;
  prov.emplace_back("urdf", source);
  prov.emplace_back("urdf_sha256", out.urdf_sha256);
  prov.emplace_back("robot", out.robot_name);
  prov.emplace_back("pivot", fmt::format("link {}, joint {}", o.pivot_link, c.pivot->name));
  prov.emplace_back("elbow", "joint " + c.elbow->name);
  prov.emplace_back("tip", out.tip);
  prov.emplace_back("plane", out.plane);
  const auto merged = [](const ReducedLink& l) {
    return fmt::format("{} ({} kg)", fmt::join(l.links, " + "), FormatNumber(l.mass));
  };
  prov.emplace_back("link1", merged(out.link1));
  prov.emplace_back("link2", merged(out.link2));
  prov.emplace_back("angles", fmt::format("theta1 = q({}) {} {:.6f} rad; theta2 = {}q({}) {} {:.6f} rad",
                                          c.pivot->name, out.theta1_offset < 0 ? "-" : "+",
                                          std::abs(out.theta1_offset), out.theta2_sign < 0 ? "-" : "", c.elbow->name,
                                          out.theta2_offset < 0 ? "-" : "+", std::abs(out.theta2_offset)));
  if (o.model_com_offsets) {
    prov.emplace_back("com_offsets", fmt::format("{:.6f} m (link 1), {:.6f} m (link 2) perpendicular to the link axes, "
                                                 "modelled as e1, e2 (--model-com-offsets)",
                                                 out.link1.com_offset, out.link2.com_offset));
  } else {
    prov.emplace_back("com_offsets",
                      fmt::format("{:.6f} m (link 1), {:.6f} m (link 2) perpendicular to the link axes, not modelled: "
                                  "up to {:.4f} N*m of gravity torque ({:.2f} % of the largest)",
                                  out.link1.com_offset, out.link2.com_offset, out.offset_gravity_torque,
                                  100.0 * out.offset_gravity_fraction));
  }
  for (const auto& [field, where] : out.sources) {
    if (field.rfind("limits.", 0) == 0 || field.size() <= 2) prov.emplace_back("source " + field, where);
  }
  if (out.model.pivot_b) {
    prov.emplace_back("pivot_b", fmt::format("held by {}: link 1 = {} from {} to joint {}; link 2 = {} from joint {} to "
                                             "joint {}'s origin; d1, c1, d2, c2, K, g as for the first pivot",
                                             out.tip, merged(out.pivot_b_link1), out.tip, c.elbow->name,
                                             merged(out.pivot_b_link2), c.elbow->name, c.pivot->name));
    prov.emplace_back("pivot_b com_offsets", fmt::format("{:.6f} m (link 1), {:.6f} m (link 2), not modelled",
                                                         out.pivot_b_link1.com_offset, out.pivot_b_link2.com_offset));
    prov.emplace_back("pivot_b against Flipped(parameters)",
                      out.flipped_difference_field.empty()
                          ? std::string("equal in every field")
                          : fmt::format("largest relative difference {:.2g} ({})", out.flipped_difference,
                                        out.flipped_difference_field));
  }
  for (const auto& note : notes) prov.emplace_back("note", note);
  prov.emplace_back("tool", fmt::format("brachio {}", Version()));
  if (!o.command_line.empty()) prov.emplace_back("command", o.command_line);
  // Keys must be unique: number repeated ones ("note 2").
  std::map<std::string, int> count;
  for (auto& [key, value] : prov) {
    if (++count[key] > 1) key += " " + std::to_string(count[key]);
  }
}

}  // namespace

Body MergeFixedLinks(const std::vector<LinkInertial>& links, const Frame& body_frame) {
  Body b;
  struct Part {
    double m;
    Vector3d c;
    Matrix3d I;
  };
  std::vector<Part> parts;
  const Frame to_body = body_frame.Inverse();
  for (const LinkInertial& l : links) {
    b.links.push_back(l.link);
    if (!l.has_inertial) continue;
    const Frame link_in_body = to_body * l.frame;
    const Frame inertial = link_in_body * l.origin;
    parts.push_back({l.mass, inertial.t, inertial.R * l.inertia * inertial.R.transpose()});
    b.mass += l.mass;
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

PlaneOfMotion DetectPlaneOfMotion(const HingeAxes& axes, const Frame& link1, const Frame& link2_in_1, Plane requested,
                                  const std::string& source) {
  const Vector3d& axis1 = axes.pivot_axis;
  const Vector3d& axis2 = axes.elbow_axis;
  if (!(axis1.norm() > 0.0)) {
    throw InputError(source, "joint " + axes.pivot_joint, "<axis xyz> is zero (expected the hinge axis)");
  }
  if (!(axis2.norm() > 0.0)) {
    throw InputError(source, "joint " + axes.elbow_joint, "<axis xyz> is zero (expected the hinge axis)");
  }
  PlaneOfMotion plane;
  const Vector3d n = axis1.normalized();                     // in link 1's frame
  const Vector3d a2 = (link2_in_1.R * axis2).normalized();   // elbow axis in link 1's frame
  const Vector3d n_root = link1.R * n;
  const Vector3d a2_root = link1.R * a2;
  constexpr double kAxisTolerance = 1e-6;  // rad: a SolidWorks export's 1.5708 for pi/2 is 3.7e-6 off
  if (requested != Plane::kAuto) {
    const Vector3d e = requested == Plane::kYZ   ? Vector3d::UnitX()
                       : requested == Plane::kXZ ? Vector3d::UnitY()
                                                 : Vector3d::UnitZ();
    const char* name = requested == Plane::kYZ ? "yz" : requested == Plane::kXZ ? "xz" : "xy";
    const char* along = requested == Plane::kYZ ? "x" : requested == Plane::kXZ ? "y" : "z";
    for (const auto& [joint, a] :
         {std::pair<std::string, Vector3d>{axes.pivot_joint, n_root}, {axes.elbow_joint, a2_root}}) {
      if (a.cross(e).norm() > 1e-4) {
        throw InputError(source, "joint " + joint,
                         fmt::format("<axis> is {} in the root frame, not normal to the {} plane (expected along "
                                     "+-{})", Vec(a), name, along));
      }
    }
  }
  if (n.cross(a2).norm() > 1e-4) {
    throw InputError(source, "joint " + axes.elbow_joint,
                     fmt::format("<axis> is {} in the root frame, not parallel to the pivot's {}: the chain is not "
                                 "planar (expected parallel hinge axes)", Vec(a2_root), Vec(n_root)));
  }
  plane.theta2_sign = n.dot(a2) > 0.0 ? 1.0 : -1.0;
  plane.normal = n;
  plane.normal_root = n_root;
  const auto close = [&](const Vector3d& e) { return n_root.cross(e).norm() <= 1e-4; };
  plane.name = close(Vector3d::UnitX()) ? "yz" : close(Vector3d::UnitY()) ? "xz" : close(Vector3d::UnitZ()) ? "xy"
                                                                                   : "normal " + Vec(n_root);
  // Gravity is −z of the root frame; in link 1's frame at q = 0:
  const Vector3d down = link1.R.transpose() * Vector3d(0.0, 0.0, -1.0);
  const double tilt = std::asin(std::min(1.0, std::abs(down.dot(n))));
  if (tilt > kAxisTolerance * 100) {
    throw InputError(source, "joint " + axes.pivot_joint,
                     fmt::format("the plane normal to its axis {} is tilted {} deg from the vertical (gravity is -z "
                                 "of the root frame; expected a vertical plane)",
                                 Vec(n_root), FormatNumber(tilt * 180.0 / M_PI)));
  }
  plane.up = -(down - down.dot(n) * n).normalized();
  plane.right = plane.up.cross(n);  // (right, up, n) right-handed: CCW about n is positive
  return plane;
}

ReducedLink ReduceLink1(const Body& body1, const Frame& link2_in_1, const PlaneOfMotion& plane,
                        const std::string& elbow_joint, const std::string& source) {
  const Vector3d& n = plane.normal;
  const Eigen::Vector2d elbow_2d = plane.Planar(link2_in_1.t);
  ReducedLink link;
  link.links = body1.links;
  link.mass = body1.mass;
  link.length = elbow_2d.norm();
  if (!(link.length > 1e-9)) {
    throw InputError(source, "joint " + elbow_joint,
                     "<origin> puts the elbow on the pivot's axis (expected link 1 to have a length in the plane)");
  }
  const Eigen::Vector2d u1 = elbow_2d / link.length;
  const Eigen::Vector2d p1(-u1.y(), u1.x());
  const Eigen::Vector2d c1 = plane.Planar(body1.com);
  link.lc = c1.dot(u1);
  link.com_offset = c1.dot(p1);
  link.com_normal = body1.com.dot(n);
  link.inertia = n.dot(body1.inertia * n);
  return link;
}

ReducedLink ReduceLink2(const Body& body2, const Frame& link2_in_1, const Vector3d& tip_in_2,
                        const PlaneOfMotion& plane, const std::string& tip, const std::string& tip_flag) {
  const Vector3d& n = plane.normal;
  const Eigen::Vector2d tip_2d = plane.Planar(link2_in_1.R * tip_in_2);
  ReducedLink link;
  link.links = body2.links;
  link.mass = body2.mass;
  link.length = tip_2d.norm();
  if (!(link.length > 1e-9)) {
    throw InputError(tip_flag, "", fmt::format("'{}' lies on the elbow's axis (expected the free gripper, away from "
                                               "the elbow)", tip));
  }
  const Eigen::Vector2d u2 = tip_2d / link.length;
  const Eigen::Vector2d p2(-u2.y(), u2.x());
  const Eigen::Vector2d c2 = plane.Planar(link2_in_1.R * body2.com);
  link.lc = c2.dot(u2);
  link.com_offset = c2.dot(p2);
  link.com_normal = (link2_in_1.R * body2.com).dot(n);
  const Vector3d n2 = link2_in_1.R.transpose() * n;
  link.inertia = n2.dot(body2.inertia * n2);
  return link;
}

namespace {

// `body` measured along the axis from `from` to `to` (plane coordinates, m), its centre of mass at `com`.
ReducedLink AlongAxis(const ReducedLink& body, const Eigen::Vector2d& com, const Eigen::Vector2d& from,
                      const Eigen::Vector2d& to) {
  ReducedLink link = body;
  link.length = (to - from).norm();
  const Eigen::Vector2d u = (to - from) / link.length;
  const Eigen::Vector2d p(-u.y(), u.x());
  link.lc = (com - from).dot(u);
  link.com_offset = (com - from).dot(p);
  return link;
}

}  // namespace

void ReduceOtherPivot(const Body& body1, const Body& body2, const ReducedLink& link1, const ReducedLink& link2,
                      const Frame& link2_in_1, const Vector3d& tip_in_2, const PlaneOfMotion& plane,
                      ReducedLink& other1, ReducedLink& other2) {
  // Everything in link 1's frame at q2 = 0, in the plane's coordinates.
  const Eigen::Vector2d pivot = Eigen::Vector2d::Zero();
  const Eigen::Vector2d elbow = plane.Planar(link2_in_1.t);
  const Eigen::Vector2d tip = plane.Planar(link2_in_1.t + link2_in_1.R * tip_in_2);
  other1 = AlongAxis(link2, plane.Planar(link2_in_1.t + link2_in_1.R * body2.com), tip, elbow);
  other2 = AlongAxis(link1, plane.Planar(body1.com), elbow, pivot);
}

AngleOffsets ComputeAngleOffsets(const Frame& link2_in_1, const Vector3d& tip_in_2, const PlaneOfMotion& plane) {
  const auto from_down = [](const Eigen::Vector2d& v) { return std::atan2(v.x(), -v.y()); };
  AngleOffsets a;
  a.theta1 = from_down(plane.Planar(link2_in_1.t));
  a.theta2 = WrapAngle(from_down(plane.Planar(link2_in_1.R * tip_in_2)) - a.theta1);
  return a;
}

}  // namespace brachio::interop::internal

namespace brachio::interop {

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
  using namespace internal;
  RequireChainOptions(o);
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

  const Chain chain = FindChain(model, o, source);
  out.pivot_joint = chain.pivot->name;
  const ChainBodies bodies = MergeChainBodies(model, chain, source);
  out.ignored = IgnoredLinks(model, bodies);

  const HingeAxes axes{chain.pivot->name, chain.elbow->name, FromVector(chain.pivot->axis),
                       FromVector(chain.elbow->axis)};
  const PlaneOfMotion plane = DetectPlaneOfMotion(axes, bodies.link1, bodies.link2_in_1, o.plane, source);
  out.theta2_sign = plane.theta2_sign;
  out.normal = plane.normal_root;
  out.plane = plane.name;

  out.link1 = ReduceLink1(bodies.body1, bodies.link2_in_1, plane, chain.elbow->name, source);
  const Tip tip = LocateTip(o, chain, bodies);
  out.tip = tip.name;
  out.link2 = ReduceLink2(bodies.body2, bodies.link2_in_1, tip.in_link2, plane, tip.name, tip.flag);
  const AngleOffsets angles = ComputeAngleOffsets(bodies.link2_in_1, tip.in_link2, plane);
  out.theta1_offset = angles.theta1;
  out.theta2_offset = angles.theta2;

  SetParameters(chain, o, out);
  if (o.both_arms) {
    ReduceOtherPivot(bodies.body1, bodies.body2, out.link1, out.link2, bodies.link2_in_1, tip.in_link2, plane,
                     out.pivot_b_link1, out.pivot_b_link2);
    SetPivotB(o, out);
  }
  SetLimits(*chain.elbow, o, source, out);
  MeasureLeftOutOffsets(out);
  WriteProvenance(chain, o, source, notes, out);
  try {
    model::Validate(out.model, source, "", false);
  } catch (const InputError& e) {
    throw InputError(source, "reduced model " + e.field(), e.message());
  }
  return out;
}

}  // namespace brachio::interop
