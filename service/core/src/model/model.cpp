#include "rwbc/core/model/model.hpp"

#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace rwbc::core {
namespace {

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  X.translation() << pose.position.x, pose.position.y, pose.position.z;
  return X;
}

// What the URDF says about one joint, read from the XML itself: urdfdom keeps joints in a
// name-sorted map and reports structural errors only on its console, so document order and
// the structural checks (roots, loops, limits, joint types) come from this pre-scan.
struct RawJoint {
  std::string name;
  std::string type;
  std::string parent;
  std::string child;
  bool has_limit{false};
};

struct RawUrdf {
  std::string robot_name;
  std::vector<std::string> links;
  std::vector<RawJoint> joints;
};

RawUrdf ScanUrdf(const std::string& xml) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw ModelError(std::string("URDF: not well-formed XML: ") + doc.ErrorStr());
  }
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw ModelError("URDF: no <robot> element");
  RawUrdf raw;
  if (const char* n = robot->Attribute("name")) raw.robot_name = n;
  for (auto* l = robot->FirstChildElement("link"); l != nullptr;
       l = l->NextSiblingElement("link")) {
    const char* n = l->Attribute("name");
    if (n == nullptr) throw ModelError("URDF: a <link> has no name");
    raw.links.emplace_back(n);
  }
  for (auto* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    RawJoint rj;
    const char* n = j->Attribute("name");
    if (n == nullptr) throw ModelError("URDF: a <joint> has no name");
    rj.name = n;
    if (const char* t = j->Attribute("type")) rj.type = t;
    const auto* p = j->FirstChildElement("parent");
    const auto* c = j->FirstChildElement("child");
    if (p == nullptr || p->Attribute("link") == nullptr || c == nullptr ||
        c->Attribute("link") == nullptr) {
      throw ModelError("URDF: joint '" + rj.name +
                       "' needs <parent link=...> and <child link=...>");
    }
    rj.parent = p->Attribute("link");
    rj.child = c->Attribute("link");
    rj.has_limit = j->FirstChildElement("limit") != nullptr;
    raw.joints.push_back(std::move(rj));
  }
  return raw;
}

void CheckStructure(const RawUrdf& raw) {
  std::set<std::string> links(raw.links.begin(), raw.links.end());
  std::map<std::string, std::string> parent_joint_of;  // child link -> joint
  for (const RawJoint& j : raw.joints) {
    if (j.type == "floating" || j.type == "planar") {
      throw ModelError("URDF: joint '" + j.name + "' is of type '" + j.type +
                       "', which the model cannot represent (use revolute, continuous, prismatic "
                       "or fixed joints; model a mobile base as x, y, theta joints)");
    }
    if (j.type != "revolute" && j.type != "continuous" && j.type != "prismatic" &&
        j.type != "fixed") {
      throw ModelError("URDF: joint '" + j.name + "' has unknown type '" + j.type + "'");
    }
    if ((j.type == "revolute" || j.type == "prismatic") && !j.has_limit) {
      throw ModelError("URDF: joint '" + j.name + "' is " + j.type +
                       " but has no <limit> (lower, upper, effort, velocity are required)");
    }
    if (links.count(j.parent) == 0) {
      throw ModelError("URDF: joint '" + j.name + "' names unknown parent link '" + j.parent + "'");
    }
    if (links.count(j.child) == 0) {
      throw ModelError("URDF: joint '" + j.name + "' names unknown child link '" + j.child + "'");
    }
    auto [it, inserted] = parent_joint_of.emplace(j.child, j.name);
    if (!inserted) {
      throw ModelError("URDF: link '" + j.child + "' is the child of two joints ('" + it->second +
                       "' and '" + j.name + "'): kinematic loops are not supported");
    }
  }
  std::vector<std::string> roots;
  for (const std::string& l : raw.links) {
    if (parent_joint_of.count(l) == 0) roots.push_back(l);
  }
  if (roots.empty()) throw ModelError("URDF: no root link (every link has a parent): a loop");
  if (roots.size() > 1) {
    throw ModelError("URDF: two root links, '" + roots[0] + "' and '" + roots[1] +
                     "': the model needs exactly one tree");
  }
}

}  // namespace

/// Builds a Model from a parsed URDF (friend of Model).
class ModelBuilder {
 public:
  ModelBuilder(const RawUrdf& raw, const urdf::ModelInterface& urdf, const ModelOptions& options)
      : raw_(raw), urdf_(urdf), options_(options) {}

  Model Build() {
    for (std::size_t i = 0; i < raw_.joints.size(); ++i) doc_order_[raw_.joints[i].name] = i;
    for (const LockedJoint& lj : options_.locked_joints) {
      const urdf::JointConstSharedPtr j = urdf_.getJoint(lj.joint);
      if (!j) throw ModelError("model options: locked joint '" + lj.joint + "' is not in the URDF");
      if (j->type == urdf::Joint::FIXED) {
        throw ModelError("model options: locked joint '" + lj.joint + "' is already fixed");
      }
      locked_[lj.joint] = lj.position;
      const double inf = std::numeric_limits<double>::infinity();
      const bool limited = j->limits && j->type != urdf::Joint::CONTINUOUS;
      m_.locked_limits_.push_back(
          {lj.joint, {limited ? j->limits->lower : -inf, limited ? j->limits->upper : inf}});
    }
    for (const JointCoupling& c : options_.couplings) {
      if (!urdf_.getJoint(c.joint)) {
        throw ModelError("model options: coupled joint '" + c.joint + "' is not in the URDF");
      }
      if (c.terms.empty()) {
        throw ModelError("model options: coupling of joint '" + c.joint + "' has no terms");
      }
      coupled_[c.joint] = c;
    }
    if (options_.mimic == MimicMode::kCoupled) {
      for (const RawJoint& rj : raw_.joints) {
        const urdf::JointConstSharedPtr j = urdf_.getJoint(rj.name);
        if (j && j->mimic && coupled_.count(rj.name) == 0) {
          coupled_[rj.name] =
              JointCoupling{rj.name,
                            {CouplingTerm{j->mimic->joint_name, j->mimic->multiplier}},
                            j->mimic->offset};
        }
      }
    }
    if (!options_.gravity_W.allFinite()) throw ModelError("model options: gravity is not finite");

    LockMasslessJoints(urdf_.getRoot());
    for (const auto& [name, position] : locked_) {
      if (coupled_.erase(name) != 0) {
        m_.warnings_.push_back("joint '" + name + "' is locked: its coupling is ignored");
      }
    }
    m_.robot_name_ = urdf_.getName();
    const urdf::LinkConstSharedPtr root = urdf_.getRoot();
    AddBody(root->name, -1, nullptr);
    AddLink(root, 0, Eigen::Isometry3d::Identity());
    ResolveCoordinates();
    FinishInertias();
    return std::move(m_);
  }

 private:
  // A movable joint whose subtree holds no mass (PR2's gripper pseudo-joints) would make M(q)
  // singular: it is locked at 0 with a warning. Returns the mass below `link`.
  double LockMasslessJoints(const urdf::LinkConstSharedPtr& link) {
    double mass = link->inertial ? std::max(0.0, link->inertial->mass) : 0.0;
    for (const urdf::JointSharedPtr& j : link->child_joints) {
      const double below = LockMasslessJoints(urdf_.getLink(j->child_link_name));
      if (below <= 0.0 && j->type != urdf::Joint::FIXED && locked_.count(j->name) == 0) {
        locked_[j->name] = 0.0;
        m_.warnings_.push_back("URDF: joint '" + j->name +
                               "' moves no mass (no <inertial> below it): locked at 0");
      }
      mass += below;
    }
    return mass;
  }

  int AddBody(const std::string& name, int parent, const urdf::Joint* joint) {
    m_.body_names_.push_back(name);
    m_.parent_.push_back(parent);
    m_.tree_joint_names_.push_back(joint != nullptr ? joint->name : std::string());
    JointType type = JointType::kFixed;
    Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    if (joint != nullptr) {
      type = joint->type == urdf::Joint::PRISMATIC  ? JointType::kPrismatic
             : joint->type == urdf::Joint::REVOLUTE ? JointType::kRevolute
                                                    : JointType::kContinuous;
      axis << joint->axis.x, joint->axis.y, joint->axis.z;
      if (axis.norm() < 1e-12)
        throw ModelError("URDF: joint '" + joint->name + "' has a zero axis");
      axis.normalize();
    }
    m_.tree_type_.push_back(type);
    m_.X_PJ_.push_back(X_PJ);
    m_.axis_.push_back(axis);
    m_.inertia_.emplace_back();
    m_.tree_terms_.emplace_back();
    m_.tree_offset_.push_back(0.0);
    return static_cast<int>(m_.body_names_.size()) - 1;
  }

  // Adds link `link` as part of body `body`, placed at X_BL in the body frame, then recurses.
  void AddLink(const urdf::LinkConstSharedPtr& link, int body, const Eigen::Isometry3d& X_BL) {
    m_.frames_.push_back(Model::Frame{link->name, body, X_BL});
    AddInertia(*link, body, X_BL);

    std::vector<urdf::JointSharedPtr> children = link->child_joints;
    std::sort(children.begin(), children.end(), [this](const auto& a, const auto& b) {
      return doc_order_.at(a->name) < doc_order_.at(b->name);
    });
    for (const urdf::JointSharedPtr& j : children) {
      const urdf::LinkConstSharedPtr child = urdf_.getLink(j->child_link_name);
      const Eigen::Isometry3d X_BJ = X_BL * ToIsometry(j->parent_to_joint_origin_transform);
      const auto locked = locked_.find(j->name);
      if (j->type == urdf::Joint::FIXED || locked != locked_.end()) {
        Eigen::Isometry3d X_BC = X_BJ;
        if (locked != locked_.end()) {
          const Eigen::Vector3d axis =
              Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
          if (j->type == urdf::Joint::PRISMATIC) {
            X_BC.translate(axis * locked->second);
          } else {
            X_BC.rotate(Eigen::AngleAxisd(locked->second, axis));
          }
        }
        AddLink(child, body, X_BC);
      } else {
        const int b = AddBody(child->name, body, j.get());
        m_.X_PJ_[b] = X_BJ;
        urdf_joints_.resize(m_.body_names_.size(), nullptr);
        urdf_joints_[b] = j.get();
        AddLink(child, b, Eigen::Isometry3d::Identity());
      }
    }
  }

  void AddInertia(const urdf::Link& link, int body, const Eigen::Isometry3d& X_BL) {
    if (!link.inertial) return;
    const urdf::Inertial& in = *link.inertial;
    if (!(in.mass >= 0.0) || !std::isfinite(in.mass)) {
      throw ModelError("URDF: link '" + link.name + "' has mass " + std::to_string(in.mass) +
                       ": expected a finite mass > 0 (remove <inertial> for a massless link)");
    }
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!I.allFinite()) throw ModelError("URDF: link '" + link.name + "' has a non-finite inertia");
    if (in.mass == 0.0) {
      // Public URDFs mark frame-only links with mass 0 and inertia 0: massless, as without
      // <inertial>. Mass 0 with a rotational inertia is not physical.
      if (I.norm() > 0.0) {
        throw ModelError("URDF: link '" + link.name +
                         "' has mass 0 but a non-zero inertia: expected a finite mass > 0");
      }
      m_.warnings_.push_back("URDF: link '" + link.name + "' has mass 0: treated as massless");
      return;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d l = eig.eigenvalues();  // ascending
    const double tol = 1e-12 * std::max(1.0, l(2));
    if (l(0) < -tol) {
      std::ostringstream os;
      os << "URDF: link '" << link.name << "' has an inertia that is not positive definite "
         << "(principal moments " << l.transpose() << " kg m^2)";
      throw ModelError(os.str());
    }
    if (l(0) <= tol) {
      // A point mass (zero rotational inertia) is common in public URDFs and harmless once
      // merged with its body's other links; M(q) stays positive definite if the tree has
      // rotational inertia where it rotates (checked by the tests, not here).
      std::ostringstream os;
      os << "URDF: link '" << link.name << "' has a singular inertia (principal moments "
         << l.transpose() << " kg m^2): treated as a point-like mass";
      m_.warnings_.push_back(os.str());
    }
    if (l(0) + l(1) < l(2) * (1.0 - 1e-9)) {
      std::ostringstream os;
      os << "URDF: link '" << link.name << "' violates the triangle inequality of its principal "
         << "moments (" << l.transpose() << " kg m^2): physically impossible";
      m_.warnings_.push_back(os.str());
    }
    const Eigen::Isometry3d X_BI = X_BL * ToIsometry(in.origin);
    const Eigen::Matrix3d I_B = X_BI.linear() * I * X_BI.linear().transpose();
    const Eigen::Vector3d c = X_BI.translation();
    Model::Inertia& acc = m_.inertia_[body];
    // Combine about the common centre of mass (parallel-axis theorem).
    const double m_total = acc.mass + in.mass;
    const Eigen::Vector3d c_total = (acc.mass * acc.com_B + in.mass * c) / m_total;
    auto shift = [](double m, const Eigen::Vector3d& d) {
      return m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    };
    acc.inertia_com_B = acc.inertia_com_B + shift(acc.mass, acc.com_B - c_total) + I_B +
                        shift(in.mass, c - c_total);
    acc.com_B = c_total;
    acc.mass = m_total;
  }

  // Independent joints become coordinates in tree (DFS = document) order, coupled joints the
  // sums of theirs; then the tree structure the dynamics read.
  void ResolveCoordinates() {
    urdf_joints_.resize(m_.num_bodies(), nullptr);
    const std::map<std::string, int> coord_of = NumberIndependentJoints();
    ReadJointLimits();
    CoupleJoints(coord_of);
    BuildCoordinateTree();
  }

  std::map<std::string, int> NumberIndependentJoints() {
    std::map<std::string, int> coord_of;
    for (int b = 1; b < m_.num_bodies(); ++b) {
      const urdf::Joint& j = *urdf_joints_[b];
      if (coupled_.count(j.name) != 0) continue;
      const int k = static_cast<int>(m_.coordinate_names_.size());
      coord_of[j.name] = k;
      m_.coordinate_names_.push_back(j.name);
      m_.coordinate_types_.push_back(m_.tree_type_[b]);
      m_.coordinate_bodies_.push_back(b);
      m_.tree_terms_[b] = {Model::TreeTerm{k, 1.0}};
    }
    return coord_of;
  }

  void ReadJointLimits() {
    const int nv = m_.nv();
    m_.lower_.resize(nv);
    m_.upper_.resize(nv);
    m_.velocity_limit_.resize(nv);
    m_.effort_limit_.resize(nv);
    for (int k = 0; k < nv; ++k) {
      const urdf::Joint& j = *urdf_joints_[m_.coordinate_bodies_[k]];
      const bool continuous = j.type == urdf::Joint::CONTINUOUS;
      const double inf = std::numeric_limits<double>::infinity();
      m_.lower_(k) = continuous || !j.limits ? -inf : j.limits->lower;
      m_.upper_(k) = continuous || !j.limits ? inf : j.limits->upper;
      m_.velocity_limit_(k) = j.limits && j.limits->velocity > 0 ? j.limits->velocity : inf;
      m_.effort_limit_(k) = j.limits && j.limits->effort > 0 ? j.limits->effort : inf;
      if (!continuous && j.limits && !(j.limits->lower <= j.limits->upper)) {
        throw ModelError("URDF: joint '" + j.name + "' has lower limit " +
                         std::to_string(j.limits->lower) + " > upper limit " +
                         std::to_string(j.limits->upper));
      }
    }
  }

  void CoupleJoints(const std::map<std::string, int>& coord_of) {
    const int nb = m_.num_bodies();
    for (int b = 1; b < nb; ++b) {
      const urdf::Joint& j = *urdf_joints_[b];
      const auto c = coupled_.find(j.name);
      if (c == coupled_.end()) continue;
      m_.tree_offset_[b] = c->second.offset;
      for (const CouplingTerm& t : c->second.terms) {
        const auto k = coord_of.find(t.source);
        if (k == coord_of.end()) {
          throw ModelError("model options: joint '" + j.name + "' is coupled to '" + t.source +
                           "', which is not an independent movable joint of the model");
        }
        if (!std::isfinite(t.multiplier)) {
          throw ModelError("model options: coupling of '" + j.name +
                           "' has a non-finite multiplier");
        }
        m_.tree_terms_[b].push_back(Model::TreeTerm{k->second, t.multiplier});
      }
    }
    for (const auto& [name, c] : coupled_) {
      bool found = false;
      for (int b = 1; b < nb && !found; ++b) found = urdf_joints_[b]->name == name;
      if (!found) {
        throw ModelError("model options: coupled joint '" + name +
                         "' is not a movable joint of the model (fixed or locked)");
      }
    }
  }

  void BuildCoordinateTree() {
    const int nb = m_.num_bodies();
    const int nv = m_.nv();
    // Subtree ranges: DFS order means body b's subtree is [b, first later body not below b).
    m_.subtree_end_.assign(nb, nb);
    for (int b = 0; b < nb; ++b) {
      int e = b + 1;
      while (e < nb && m_.IsAncestor(b, e)) ++e;
      m_.subtree_end_[b] = e;
    }
    // Coordinate tree for the sparse factorisation of M: parent = nearest ancestor body that
    // carries an independent coordinate. Couplings to non-ancestors break the pattern.
    std::vector<int> coord_of_body(nb, -1);
    for (int k = 0; k < nv; ++k) coord_of_body[m_.coordinate_bodies_[k]] = k;
    m_.coordinate_parent_.assign(nv, -1);
    for (int k = 0; k < nv; ++k) {
      for (int a = m_.parent_[m_.coordinate_bodies_[k]]; a > 0; a = m_.parent_[a]) {
        if (coord_of_body[a] >= 0) {
          m_.coordinate_parent_[k] = coord_of_body[a];
          break;
        }
      }
    }
    m_.tree_coordinate_.assign(nb, -1);
    for (int b = 1; b < nb; ++b) {
      const std::vector<Model::TreeTerm>& terms = m_.tree_terms_[b];
      if (terms.size() == 1 && terms[0].multiplier == 1.0)
        m_.tree_coordinate_[b] = terms[0].coordinate;
    }
    m_.tree_sparse_ = true;
    for (int b = 1; b < nb; ++b) {
      if (coord_of_body[b] >= 0) continue;
      for (const Model::TreeTerm& t : m_.tree_terms_[b]) {
        if (!m_.IsAncestor(m_.coordinate_bodies_[t.coordinate], b)) m_.tree_sparse_ = false;
      }
    }
  }

  void FinishInertias() {
    m_.gravity_W_ = options_.gravity_W;
    m_.total_mass_ = 0.0;
    for (const Model::Inertia& in : m_.inertia_) m_.total_mass_ += in.mass;
    // A moving body needs mass somewhere in its subtree, otherwise M is singular.
    for (int b = m_.num_bodies() - 1; b >= 1; --b) {
      double subtree = 0.0;
      for (int c = b; c < m_.subtree_end_[b]; ++c) subtree += m_.inertia_[c].mass;
      if (!(subtree > 0.0)) {
        throw ModelError("URDF: joint '" + m_.tree_joint_names_[b] +
                         "' moves no mass (its subtree has no <inertial>): M(q) would be singular");
      }
    }
  }

  const RawUrdf& raw_;
  const urdf::ModelInterface& urdf_;
  const ModelOptions& options_;
  Model m_;
  std::map<std::string, std::size_t> doc_order_;
  std::map<std::string, double> locked_;
  std::map<std::string, JointCoupling> coupled_;
  std::vector<const urdf::Joint*> urdf_joints_;
};

Model Model::FromUrdfString(const std::string& urdf_xml, const ModelOptions& options) {
  const RawUrdf raw = ScanUrdf(urdf_xml);
  CheckStructure(raw);
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(urdf_xml);
  if (!urdf) throw ModelError("URDF: urdfdom could not parse the model '" + raw.robot_name + "'");
  return ModelBuilder(raw, *urdf, options).Build();
}

Model Model::FromUrdfFile(const std::string& path, const ModelOptions& options) {
  std::ifstream in(path);
  if (!in) throw ModelError("URDF: cannot open '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return FromUrdfString(ss.str(), options);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

std::optional<std::pair<double, double>> Model::LockedJointLimits(
    std::string_view joint_name) const {
  for (const auto& [name, limits] : locked_limits_) {
    if (name == joint_name) return limits;
  }
  return std::nullopt;
}

std::optional<int> Model::FindCoordinate(std::string_view joint_name) const {
  for (int k = 0; k < nv(); ++k) {
    if (coordinate_names_[k] == joint_name) return k;
  }
  return std::nullopt;
}

int Model::CoordinateIndex(std::string_view joint_name) const {
  if (auto k = FindCoordinate(joint_name)) return *k;
  throw ModelError("model '" + robot_name_ + "': no independent joint named '" +
                   std::string(joint_name) + "'");
}

std::optional<int> Model::FindFrame(std::string_view frame_name) const {
  for (int f = 0; f < num_frames(); ++f) {
    if (frames_[f].name == frame_name) return f;
  }
  return std::nullopt;
}

int Model::FrameIndex(std::string_view frame_name) const {
  if (auto f = FindFrame(frame_name)) return *f;
  throw ModelError("model '" + robot_name_ + "': no frame (link) named '" +
                   std::string(frame_name) + "'");
}

bool Model::IsAncestor(int a, int b) const {
  while (b > a) b = parent_[b];
  return a == b;
}

}  // namespace rwbc::core
